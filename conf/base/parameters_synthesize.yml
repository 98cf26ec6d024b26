# The built-in demo avatars (docs/architecture.md, "The built-in demo avatars"). Avatar ids are <prefix><index:02d>.
# Changing `count` or `prefix` changes the pipelines' namespaces: they are read when the
# pipelines are built, so set them here (or in conf/local), not with --params.
synthesize:
  count: 6                      # demo avatars
  prefix: demo_                 # their ids: <prefix><index:02d>
  gaussians_per_avatar: 50000
  timesteps: 24                 # frames of each rig's motion
  seed: 7
