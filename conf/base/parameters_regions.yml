# Face regions of every avatar (segment pipeline, node find_regions): MediaPipe's face landmarks found on
# renders of the neutral head, lifted onto the mesh (or the Gaussians of a plain capture) and grown into
# the region vocabulary (scalp, forehead, brows, eyes, nose, cheeks, mustache/beard zones, lips, ears, neck,
# clothing, skin). Regions a rig already has (demo heads, FLAME masks) keep priority. They name segments.
# The measurements behind the rules: docs/segmentation.md, "Settings and their measured windows".
regions:
  views: {front: [0, 0], left: [25, 0], right: [-25, 0], low: [0, -15]}  # yaw, pitch (degrees) MediaPipe looks from
  image_size: 512           # pixels of those renders
  distance: 2.6             # camera distance in head sizes
  use_rig_regions: true     # false: landmarks only (what the demo heads' region scores measure)
  rig_region_map: {}        # more rig region names -> vocabulary names (null: leave to the landmarks)
  rules:                    # region growth rules (regions/grow.py GrowRules, which holds the rest), in eye distances
    brow_grow: 0.12         # the landmark brow outline grows by this much all round
    brow_zone_grow: 0.12    # the zone round it where the brow's dark hair is looked for
    brow_close: 0.0         # zone elements this close to that hair join the brow (0: only the dark faces themselves)
    brow_by_position: 1.0   # DEPARTURE: a Gaussian on a skin / forehead face takes the brow its position lies in; 0: off
    mustache_below_nose_share: 0.22  # the mustache zone starts this share of the way from the nose's base to the mouth
    lips_grow: 0.03         # DEPARTURE: the outer lip contour grows by this much; 0: MediaPipe's contour
    lid_min_opacity: 0.006  # DEPARTURE: hidden eyeball Gaussians more opaque than this draw the lids: skin; 0: off
  picture_size: 320         # pixels per view of data/08_reporting/<avatar>/regions.png
