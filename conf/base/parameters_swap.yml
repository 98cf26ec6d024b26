# The swap pipeline (paper: "Face Swap"). Either name one transfer on the command line:
#   kedro run --pipelines=swap --params "swap.source=demo_00,swap.segments=[beard],swap.target=demo_01"
# or list several under `transfers` (each may override strategy, n, o, hair_transplant, timestep). The defaults:
# faceparts_pipeline/swap/plan.py, SwapSettings (`--params "swap.source=..."` replaces this whole mapping).
swap:
  source: null              # the avatar the segments come from
  segments: null            # semantic names (beard, mustache, hair, left_eyebrow, ...) or segment ids (c1_s0)
  target: null              # the avatar they go onto
  strategy: replacement     # replacement | overlap
  n: 2                      # replacement: drop a target triangle's own Gaussians when more than n segment Gaussians land in it
  o: 0.3                    # overlap: the target's Gaussians in receiving triangles keep o x their opacity
  hair_transplant: false    # also move the target mesh under the segment to the source's shape
  timestep: null            # timestep of the global PLY written for viewers (null: neutral)
  transfers:                # the project's transfers (none in the code)
    - {source: demo_00, segments: [beard], target: demo_01}
