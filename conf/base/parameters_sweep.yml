# The sweep (paper: bottleneck sizes 3..7, eps and min_samples tuned per avatar by eye). One MLflow
# child run per (avatar, k, variant, eps, min_samples) under one parent run; clustering re-runs for
# every cell on the model of its k. `avatars` is read when the pipelines are built (null: the configured avatars).
sweep:
  avatars: [demo_00, demo_01]  # null: the configured avatars
  k: [3, 4, 5, 6, 7]          # bottleneck sizes, one model each
  eps: [auto]               # the eps grid of DBSCAN variants that name none (and of the run without variants)
  min_samples: 10           # or a list; a variant's own value wins
  # Clustering variants: segment.dbscan overrides plus `split` (the region split on / off); list values are
  # swept. Without `variants`, the segment pipeline's own settings run over `eps` x `min_samples`.
  variants:
    project: {}                                                 # the segment pipeline's defaults (surface, attach, split)
    surface: {split: false}                                     # the same clustering without the region split
    hdbscan: {method: hdbscan, split: false}                    # density-adaptive (scikit-learn's HDBSCAN)
    dbscan_spacing: {method: dbscan, eps: auto, split: false}   # DBSCAN, eps from each channel's own spacing
    paper:  # the paper's: DBSCAN over its eps / min_samples ranges, noise dropped, no region split
      {method: dbscan, eps: [0.002, 0.005, 0.01, 0.02], min_samples: [50, 100, 150], noise: drop, whole_pieces: false, split: false}
  training:               # merged over segment.training
    epochs: 20
