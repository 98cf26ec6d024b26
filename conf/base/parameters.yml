# Avatars the segment / swap / evaluate pipelines run on: folders under data/01_raw/avatars/.
# null means "the demo avatars of parameters_synthesize.yml".
avatars: null
