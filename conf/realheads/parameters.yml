# Real heads: the two LAM avatars of ../shared/realdata (LAM archives, MIT licensed; `make realdata`
# links them, the ARKit clip and their ground truth under data/01_raw/avatars/<id>/, nothing is copied
# into the repository). Run every pipeline on them with this configuration environment:
#   KEDRO_ENV=realheads kedro run --pipelines=segment
# (KEDRO_ENV rather than --env: the avatar namespaces are built before Kedro reads --env.)
avatars: [lam_nyx, lam_p2-1]

swap:  # replaces base's swap block whole (Kedro merges top-level keys), so every key is here
  source: null
  segments: null
  target: null
  strategy: replacement
  n: 2
  o: 0.3
  hair_transplant: false
  timestep: null
  transfers:
    - {source: lam_p2-1, segments: [beard], target: lam_nyx}
    - {source: lam_nyx, segments: [hair], target: lam_p2-1, hair_transplant: true}

sweep:  # the real heads beside two demo heads (`make demo` or `kedro run --pipelines=synthesize` makes those);
  # replaces base's sweep block whole, so every key is here
  avatars: [lam_nyx, lam_p2-1, demo_00, demo_01]
  k: [3, 4, 5, 6, 7]
  eps: [auto]
  min_samples: 10
  variants:
    project: {}
    surface: {split: false}
    hdbscan: {method: hdbscan, split: false}
    dbscan_spacing: {method: dbscan, eps: auto, split: false}
    paper:
      {method: dbscan, eps: [0.002, 0.005, 0.01, 0.02], min_samples: [50, 100, 150], noise: drop, whole_pieces: false, split: false}
  training:
    epochs: 20
