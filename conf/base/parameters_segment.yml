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
    # `epochs` is the most training runs (and the length of the tau schedule); it stops earlier once the loss
    # has settled in the hard phase (from `hard_from`): no epoch among the last `stop_patience` beat the best
    # earlier hard-phase epoch by more than `stop_min_delta` (relative), after at least `min_epochs`. The log
    # says when and how many epochs it saved. stop_patience: 0 = always run `epochs`.
    stop_patience: 5
    stop_min_delta: 0.01
    min_epochs: 10
    cpu_bf16: false         # true: MLPs in bf16 autocast on the CPU (tables, loss, Adam stay float32; CUDA unchanged)
  dbscan:                   # group clustering inside each channel (the block keeps the paper's name)
    # DEPARTURE from the paper (which runs DBSCAN): "surface" = connected components over the mesh:
    # Gaussians of a channel are neighbours when their bound triangles are at most `surface_rings`
    # shared-vertex steps apart; parts that touch in space but not on the mesh stay apart, at any
    # density. Needs a rig and a binding: plain 3DGS falls back to "dbscan" (logged).
    # "dbscan": the paper's; "hdbscan": scikit-learn's HDBSCAN (no eps; min_cluster_size = min_samples).
    method: surface
    # DEPARTURE: "auto" = 2 x the channel's median distance to its min_samples-th neighbour (its own
    # spacing; the paper tunes eps by hand). "knee": the knee of the k-distance curve (the former
    # auto; lands on the sparse tail, 1.5-2 cm on real heads). Or metres, as in the paper (0.001-0.02).
    eps: auto
    eps_scale: 1.0          # multiplies an "auto" / "knee" eps
    min_samples: 10         # DBSCAN's; for surface / hdbscan the smallest cluster (smaller ones are noise)
    # surface: how far apart (in shared-vertex steps) two bound triangles may be. "auto" = the channel's
    # median distance to its min_samples-th neighbour over the mesh, in steps, rounded up: 1-2 on the
    # demo heads, 2-4 on LAM heads (one Gaussian per vertex), more on sparse avatars. Or an integer.
    surface_rings: auto
    surface_radius: null    # surface: null = mesh only; "eps" or metres = also within that distance in space
    # surface: true = DBSCAN's core rule with neighbourhoods over the mesh (a face is core when min_samples
    # Gaussians of its channel lie within reach): thin bridges stop joining parts (on LAM p2-1 the hair
    # segment stops swallowing brows and goatee), but demo hair splits a little (IoU 0.98 vs 1.00). Needs
    # surface_radius: null.
    surface_core: false
    # DEPARTURE: every separate piece of the mesh but the largest (eyeballs, teeth: they move rigidly on
    # their own) is one segment, whatever the channels of its Gaussians (filed under the piece's majority
    # channel). false = the paper's: pieces split by channel like everything else.
    whole_pieces: true
    # DEPARTURE: "attach" gives every noise point the segment of its nearest clustered neighbour in its
    # channel (no Gaussian lost); "keep" makes each channel's noise one explicit segment; "drop" is the
    # paper's. The noise_fraction metric counts noise before attachment either way.
    noise: attach
  # DEPARTURE: the Gaussians of each of `parts`' face region (the rig's regions, or the landmark regions)
  # become one segment, gathered from whatever segments and channels clustering put them in; strand parts
  # (brows, beard, mustache) only from channels other than the skin's (the channel with the largest share of
  # its Gaussians on skin regions), so a beardless chin stays skin. Real heads need it: brows run into the hairline and a
  # goatee into the sideburns over the surface itself, lips are skin-coloured, an eye spans channels.
  split:
    enabled: true
    parts: [left_eyebrow, right_eyebrow, left_eye, right_eye, lips, mustache, beard, clothing]
    # strand parts take only Gaussians darker than the skin's median luminance by this share (null: no colour
    # rule): on lam_nyx the chin's skin fell in a non-skin channel and became a 334-Gaussian "beard"
    # DEPARTURE (issue 13): 0.3, the bar the brow region rule (regions.rules.brow_darker) sets too (was 0.2)
    strand_darker: 0.3
    # DEPARTURE (issue 13): strand parts take only Gaussians at least this opaque (0 = all). LAM draws the shading round
    # the brows and the ink hatching of p2-1's jaw with faint dark Gaussians (median opacity 0.15-0.18, the hair's
    # 0.26-0.41) that the ground truth's labeller, going by what the renders show, counts as skin
    strand_min_opacity: 0.15
    # DEPARTURE (issue 13): ... judged as seen: a round splat counts opacity x the largest share of it a view round the
    # head shows (render/visibility.py), as the labeller saw it; a strand splat (elongation >= semantic.min_elongation)
    # its own opacity, since in a volumetric brow or beard the outer strands hide the inner ones (without that
    # exception demo_00's brows fell to 0.64, its beard to 0.53). The shading under p2-1's brows is half hidden by the
    # brow: p2-1's brows 0.68 / 0.65 -> 0.73 / 0.72, nyx's 0.59 / 0.69 -> 0.57 / 0.67 (against the first ground truth,
    # before its brow tails were mended). false = raw opacity
    strand_seen: true
    # DEPARTURE (issue 25): zones seed and name, they do not cut. The `parts` grow on from
    # what their zone cut out, over the surface, through the Gaussians that look like them (nearer to the part's look
    # than to the skin's, the clothing's and the lips'; at least `contrast` CIELAB units from the skin), taking from
    # the lips and the hair off the scalp; a hair part (the hair too) whose look is nearer than `contrast` to the skin
    # is no hair part (shading, a bald scalp). Only segments made as a part carry a hair part's name.
    grow:
      enabled: true
      contrast: 10.0
      parts: [mustache, beard]  # the brows' fill-in does better on LAM brows (nyx's right brow 0.77 vs 0.54 grown)
    # DEPARTURE (issue 13): the hair segment (the one holding most of the scalp region) is cleaned along the regions.
    # Over the surface it runs from the hairline down the face's dark lines (LAM's nostrils, lids, jaw ink), and the
    # hair's light strands and highlights fall in the skin's channels: its Gaussians in `never_in` and those off the
    # scalp not darker than the skin by `darker` leave it; scalp Gaussians that a view round the head shows by at least
    # `min_shown` of themselves join it (the skin under the hair and LAM's inner scalp sheet are hidden). Real heads'
    # hair 0.65 / 0.58 -> 0.73 / 0.74 (nyx / p2-1); darker 0.3-0.5 and min_shown 0.75-0.9 all >= 0.71. false = off
    # DEPARTURE (issue 13): each of `parts` also takes the Gaussians within `near` metres of it that the renders of the
    # face (10 views, render/visibility.py FACE) show mostly where the part's Gaussians, rendered alone, cover at least
    # `coverage` alpha: the light Gaussians between a LAM brow's strands and the half-hidden inner ones that show only
    # through it, which a person circling the brow takes with it (the shading round it shows beside it and stays out).
    # Parts drawn with strands (median elongation >= semantic.min_elongation: the demo heads') are left alone.
    # Brows 0.62 / 0.67 -> 0.80 / 0.75 (nyx), 0.71 / 0.70 -> 0.74 / 0.77 (p2-1); coverage 0.25-0.45 and near 4-9 mm all
    # >= 0.70; on p2-1's goatee (mostly jaw hatching) it adds the hatching's neighbours (0.30 -> 0.29), so not listed.
    # enabled: false = off
    fill_in:
      enabled: true
      parts: [left_eyebrow, right_eyebrow]
      coverage: 0.35
      near: 0.006
    hair:
      enabled: true
      min_shown: 0.85
      darker: 0.4
      never_in: [nose, left_cheek, right_cheek, lips, mustache_zone, beard_zone, left_brow, right_brow, left_eye, right_eye]
  # rig region -> part name; a strand part must look like strands: elongated splats (median longest /
  # second axis >= min_elongation), or a channel that does not carry the skin (real captures' brows are not elongated)
  semantic:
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
