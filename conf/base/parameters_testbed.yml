# The facial-hair test bed (docs/testbed.md): every catalogue entry grown on every head, each written as an avatar
# data/01_raw/avatars/<head>__<style>[_<colour>]/ (point_cloud.ply, rig.npz, ground_truth.parquet), plus
# data/08_reporting/testbed/catalogue.png and catalogue.json. Like `synthesize`, the heads and variants are read
# when the pipelines are built: set them here, in conf/local or in an environment (conf/testbed), not with --params.
testbed:
  heads: null  # avatar ids under data/01_raw/avatars/ with a ground_truth.parquet; null: the demo avatars
  seed: 25     # every variant's own seed derives from it, the head, the style and the colour
  # `style` in its own colour (black), or `style/colour`; colours: black, brown, blond, grey, red. Styles joined
  # by `+` grow on one head (the last entry: issue 25's third head, thick brows, a goatee down over the collar and
  # a mustache drooping past the mouth corners)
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
  sheet:  # one front and one three-quarter render per variant (the project's CPU renderer)
    image_size: 256  # pixels of each view
    distance: 2.0  # head sizes from the head's centre
    views: {front: [0.0, -5.0], three_quarter: [35.0, -10.0]}  # yaw, pitch (degrees)
