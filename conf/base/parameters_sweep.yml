# The sweep (paper: bottleneck sizes 3..7, eps tuned per avatar). One MLflow child run per
# (avatar, k, eps) under one parent run; DBSCAN re-runs for each eps on the model of its k.
# `avatars` is read when the pipelines are built (null: the configured avatars).
sweep:
  avatars: [demo_00, demo_01]
  k: [3, 4, 5, 6, 7]
  eps: [auto, 0.004, 0.008]
  min_samples: 10
  training:               # merged over segment.training
    epochs: 20
