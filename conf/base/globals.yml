# Paths to your own FLAME files, for GaussianAvatars avatars that come with flame_param.npz.
# FLAME is licensed (https://flame.is.tue.mpg.de): it never ships with this project. Set the paths
# in conf/local/globals.yml (git-ignored), e.g.
#   flame:
#     model: /home/me/flame/generic_model.pkl   # FLAME 2020, or flame2023.pkl
#     masks: /home/me/flame/FLAME_masks.pkl     # optional: named regions (lips, nose, eye_region, ...)
flame:
  model: null
  masks: null
