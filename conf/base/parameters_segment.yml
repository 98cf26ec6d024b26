# The segment pipeline (paper: "Avatar Feature Disentanglement" and "Group Clustering").
segment:
  timestep: null            # rig timestep to globalize at; null = the rig's neutral one
  model:
    k: 3                    # bottleneck channels (the paper studies 3..7; 3 is its most interpretable)
    hidden: 256
    use_hash_grid: true     # false: raw xyz input (ablation)
    gumbel: true            # false: plain softmax (ablation)
    hash_grid:
      num_levels: 16
      features_per_level: 2
      log2_table_size: 19
      min_res: 16
      max_res: 2048
    seed: 0
  training:
    epochs: 40
    batch_size: 8192
    lr: 0.001               # MLPs
    table_lr: 0.01          # hash tables
    tau_start: 1.0          # Gumbel-Softmax temperature, annealed geometrically ...
    tau_end: 0.1            # ... to this
    hard_from: 0.5          # fraction of epochs after which samples are one-hot (straight-through)
    usage_weight: 0.0       # appendix losses, off as in the paper's main results
    sparsity_weight: 0.0
    seed: 0
  dbscan:
    eps: auto               # "auto": the knee of each channel's k-distance curve; or metres
    eps_scale: 1.0          # multiplies the auto eps
    min_samples: 10
  semantic:                 # rig region -> part name; strand parts must look like strands
    regions:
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
    strand_parts: [hair, beard, mustache, left_eyebrow, right_eyebrow]
    min_elongation: 2.0     # median longest/second axis for a strand part
