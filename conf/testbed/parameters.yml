# The facial-hair test bed on the two real LAM heads (docs/testbed.md). `make realdata` first, then
#   KEDRO_ENV=testbed kedro run --pipelines=testbed    # grows every variant, writes the catalogue sheet
#   KEDRO_ENV=testbed kedro run --pipelines=segment    # segments (and scores) every variant
# (KEDRO_ENV rather than --env: the avatar namespaces are built before Kedro reads --env.)
#   KEDRO_ENV=testbed faceparts-pipeline swap --source lam_p2-1__goatee_long --segments beard --target lam_nyx
# `testbed` replaces base's block whole (Kedro merges top-level keys), so every key is here; `avatars` is the heads
# as they are, then every variant the block makes (tests/testbed checks that the lists agree).
testbed:
  heads: [lam_nyx, lam_p2-1]
  seed: 25
  variants:
    - full_beard
    - full_beard/brown
    - full_beard/blond
    - full_beard/grey
    - full_beard/red
    - goatee_short
    - goatee_long
    - chin_strap
    - soul_patch
    - stubble
    - pencil_mustache
    - chevron_mustache
    - horseshoe_mustache
    - handlebar_mustache
    - thin_brows
    - thick_brows
    - bushy_brows
    - joined_brows
    - bald
    - clean_shaven
    - goatee_long+horseshoe_mustache+thick_brows
  sheet:
    image_size: 256
    distance: 2.0
    views: {front: [0.0, -5.0], three_quarter: [35.0, -10.0]}

avatars:
  - lam_nyx
  - lam_p2-1
  - lam_nyx__full_beard
  - lam_nyx__full_beard_brown
  - lam_nyx__full_beard_blond
  - lam_nyx__full_beard_grey
  - lam_nyx__full_beard_red
  - lam_nyx__goatee_short
  - lam_nyx__goatee_long
  - lam_nyx__chin_strap
  - lam_nyx__soul_patch
  - lam_nyx__stubble
  - lam_nyx__pencil_mustache
  - lam_nyx__chevron_mustache
  - lam_nyx__horseshoe_mustache
  - lam_nyx__handlebar_mustache
  - lam_nyx__thin_brows
  - lam_nyx__thick_brows
  - lam_nyx__bushy_brows
  - lam_nyx__joined_brows
  - lam_nyx__bald
  - lam_nyx__clean_shaven
  - lam_nyx__goatee_long-horseshoe_mustache-thick_brows
  - lam_p2-1__full_beard
  - lam_p2-1__full_beard_brown
  - lam_p2-1__full_beard_blond
  - lam_p2-1__full_beard_grey
  - lam_p2-1__full_beard_red
  - lam_p2-1__goatee_short
  - lam_p2-1__goatee_long
  - lam_p2-1__chin_strap
  - lam_p2-1__soul_patch
  - lam_p2-1__stubble
  - lam_p2-1__pencil_mustache
  - lam_p2-1__chevron_mustache
  - lam_p2-1__horseshoe_mustache
  - lam_p2-1__handlebar_mustache
  - lam_p2-1__thin_brows
  - lam_p2-1__thick_brows
  - lam_p2-1__bushy_brows
  - lam_p2-1__joined_brows
  - lam_p2-1__bald
  - lam_p2-1__clean_shaven
  - lam_p2-1__goatee_long-horseshoe_mustache-thick_brows
