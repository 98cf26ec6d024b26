# The segment pipeline (paper: "Avatar Feature Disentanglement" and "Group Clustering"). One line per setting; the
# method, the departures from the paper and the measurements behind each value: docs/segmentation.md. Every value
# here is the code's default (segment/settings.py and the classes it names); tests/test_settings_defaults.py says so.
segment:
  timestep: null            # rig timestep to globalize at; null: the rig's neutral one
  model:
    k: 3                    # bottleneck channels (the paper studies 3..7; 3 is its most interpretable)
    hidden: 256             # width of the MLPs
    use_hash_grid: true     # false: raw xyz input (ablation)
    gumbel: true            # false: plain softmax (ablation)
    hash_grid:              # Instant-NGP's multiresolution hash encoding
      num_levels: 16
      features_per_level: 2
      log2_table_size: 19
      min_res: 16
      max_res: 2048
    seed: 0
  training:
    epochs: 40              # the most training runs, and the length of the tau schedule
    batch_size: 8192
    lr: 0.001               # MLPs
    table_lr: 0.01          # hash tables
    tau_start: 1.0          # Gumbel-Softmax temperature, annealed geometrically ...
    tau_end: 0.1            # ... to this
    hard_from: 0.5          # fraction of epochs after which samples are one-hot (straight-through)
    usage_weight: 0.0       # appendix losses, off as in the paper's main results
    sparsity_weight: 0.0
    seed: 0
    stop_patience: 5        # stop once no epoch of the last 5 beat the best earlier hard-phase one ...; 0: run `epochs`
    stop_min_delta: 0.01    # ... by more than this share ...
    min_epochs: 10          # ... after at least this many epochs
    cpu_bf16: false         # true: MLPs in bf16 autocast on the CPU (tables, loss, Adam stay float32; CUDA unchanged)
  dbscan:                   # group clustering inside each channel (the block keeps the paper's name)
    method: surface         # DEPARTURE: connected components over the mesh; "dbscan": the paper's; "hdbscan"
    eps: auto               # DEPARTURE: 2 x the channel's own spacing; "knee": the k-distance knee; or metres
    eps_scale: 1.0          # multiplies an "auto" / "knee" eps
    min_samples: 10         # DBSCAN's; for surface / hdbscan the smallest cluster (smaller ones are noise)
    surface_rings: auto     # surface: shared-vertex steps between neighbours; "auto": from the channel's spacing
    surface_radius: null    # surface: null = mesh only; "eps" or metres = also within that distance in space
    surface_core: false     # surface: true = DBSCAN's core rule over the mesh (needs surface_radius: null)
    whole_pieces: true      # DEPARTURE: a separate mesh piece (eyeball, teeth) is one segment; false: the paper's
    noise: attach           # DEPARTURE: noise joins its nearest segment; "keep": one noise segment; "drop": the paper's
  split:                    # DEPARTURE: each of `parts`' face region becomes one segment, whatever its channels
    enabled: true
    parts: [left_eyebrow, right_eyebrow, left_eye, right_eye, lips, mustache, beard, clothing]
    strand_darker: 0.3      # brows take only Gaussians this share darker than the skin (null: none); beard, mustache: grow.seed_contrast
    strand_min_opacity: 0.1875  # ... and at least this opaque (0: all)
    strand_seen: true       # ... judged as seen: a round splat's opacity x the share a view shows; false: raw opacity
    grow:                   # DEPARTURE: zones seed and name; the parts grow on through Gaussians that look like them
      enabled: true
      seed_contrast: 15.0   # CIELAB units from the skin a beard's or mustache's seed in its zone must reach ...
      contrast: 12.5        # ... and what it grows into (a lower bar: hysteresis, so shading alone seeds nothing)
      parts: [mustache, beard, left_eyebrow, right_eyebrow]  # the parts that grow on (the brows from what strand_darker keeps)
      hair_contrast: 7.5    # CIELAB units from the skin the hair must reach to be named hair (a bald scalp is skin)
    fill_in:                # DEPARTURE: a part takes what the face's renders show where it draws
      enabled: true
      parts: [left_eyebrow, right_eyebrow]
      coverage: 0.35        # alpha a part's Gaussians, rendered alone, cover on its pixels
      near: 0.006           # metres: only Gaussians this close to the part join it
    hair:                   # DEPARTURE: the hair segment (most of the scalp region) cleaned along the regions
      enabled: true
      min_shown: 0.85       # a scalp Gaussian a view shows by at least this share of itself joins the hair
      darker: 0.4           # off the scalp the hair keeps only Gaussians this share darker than the skin
      never_in: [nose, left_cheek, right_cheek, lips, mustache_zone, beard_zone, left_brow, right_brow, left_eye, right_eye]
  semantic:                 # names of segments
    regions:                # rig region -> part name
      scalp: hair
      left_brow: left_eyebrow
      right_brow: right_eyebrow
      left_eye: left_eye
      right_eye: right_eye
      beard_zone: beard
      mustache_zone: mustache
      lips: lips
      clothing: clothing
      neck: skin
      skin: skin
      forehead: skin
      nose: skin
      left_cheek: skin
      right_cheek: skin
      left_ear: skin
      right_ear: skin
    strand_parts: [hair, beard, mustache, left_eyebrow, right_eyebrow]  # parts that must look like strands
    min_elongation: 2.0     # median longest / second axis of a strand part's splats (or a channel not the skin's)
