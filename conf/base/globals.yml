# Where every dataset of conf/base/catalog.yml lives: a folder (relative to the project, or absolute)
# or an fsspec URL (s3://bucket/faceparts with s3fs, gs://... with gcsfs). Override it in
# conf/local/globals.yml, with the FACEPARTS_DATA_ROOT environment variable, or per run with
# `kedro run --params data_root=...`. On a Dask cluster it must be a root every worker sees.
data_root: ${oc.env:FACEPARTS_DATA_ROOT,data}

# Paths to your own FLAME files, for GaussianAvatars avatars that come with flame_param.npz.
# FLAME is licensed (https://flame.is.tue.mpg.de): it never ships with this project. Set the paths
# in conf/local/globals.yml (git-ignored), e.g.
#   flame:
#     model: /home/me/flame/generic_model.pkl   # FLAME 2020, or flame2023.pkl
#     masks: /home/me/flame/FLAME_masks.pkl     # optional: named regions (lips, nose, eye_region, ...)
flame:
  model: null
  masks: null

# LAM avatars (Large Avatar Model: a *.zip, or the unpacked folder, with skin.glb + offset.ply) in
# data/01_raw/avatars/<id>/ are read when the folder has no point_cloud.ply / rig.npz. Their rig is the
# head mesh driven by an ARKit blendshape clip (JSON with `names` and `frames[i].weights`) plus a gentle
# head turn; timestep 0 is always neutral. An `arkit_clip.json` beside the archive wins over `clip`;
# with neither, the project's own clip is used (blinks, jaw open, smile, brow raise).
#   lam:
#     clip: /home/me/clips/arkit_clip.json
#     timesteps: 20
lam:
  clip: null      # path to an ARKit clip JSON used by every LAM avatar without its own arkit_clip.json
  timesteps: 20   # rig timesteps (neutral + clip frames spread evenly over the clip)
