# The built-in demo avatars (docs/architecture.md, "The built-in demo avatars"). Avatar ids are <prefix><index:02d>.
# Changing `count` or `prefix` changes the pipelines' namespaces: they are read when the
# pipelines are built, so set them here (or in conf/local), not with --params.
synthesize:
  count: 6
  prefix: demo_
  gaussians_per_avatar: 50000
  timesteps: 24
  seed: 7
