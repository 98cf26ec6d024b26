# Face regions of every avatar (segment pipeline, node find_regions): MediaPipe's face landmarks found on
# renders of the neutral head, lifted onto the mesh (or the Gaussians of a plain capture) and grown into
# the region vocabulary (scalp, forehead, brows, eyes, nose, cheeks, mustache/beard zones, lips, ears, neck,
# clothing, skin). Regions a rig already has (demo heads, FLAME masks) keep priority. They name segments.
regions:
  views: {front: [0, 0], left: [25, 0], right: [-25, 0], low: [0, -15]}  # yaw, pitch (degrees) MediaPipe looks from
  image_size: 512           # pixels of those renders
  distance: 2.6             # camera distance in head sizes
  use_rig_regions: true     # false: landmarks only (what the demo heads' region scores measure)
  rig_region_map: {}        # more rig region names -> vocabulary names (null: leave to the landmarks)
  rules:                    # the growth rules (regions/grow.py GrowRules); every one measured in eye distances
    brow_grow: 0.12         # brows grow 0.12 (default 0.06): LAM's landmark brows sit a few mm above the real ones ...
    brow_zone_grow: 0.12    # ... so their dark hair is looked for that far round the landmark brow (default 0.06) ...
    brow_close: 0.0         # ... and only the dark faces themselves are the brow (default 0.03: LAM's skin there is sparse)
    # DEPARTURE (issue 13): LAM's mesh is sparse at the brows (2.2 mm between vertices, one Gaussian each), so a brow's
    # tail and lower edge lie on large faces labelled skin; a Gaussian on a landmark skin / forehead face takes the brow
    # its own position lies in (p2-1's brows kept 38-40% of their Gaussians without it). Rig regions keep priority. 0 = off
    brow_by_position: 1.0
    mustache_below_nose_share: 0.22  # the mustache zone starts 0.22 of the way down from the nose's base to the mouth
                            # corners: a share of the face's own upper lip, so narrow-set eyes do not move it into the nose
    # DEPARTURE (issue 13): on LAM heads the lip corners and the upper lip line lie just outside MediaPipe's outer lip
    # contour (lips IoU 0.67 / 0.56 -> 0.77 / 0.78 on nyx / p2-1 at 0.03; 0.02-0.06 all above 0.74); default 0
    lips_grow: 0.03
    # DEPARTURE (issue 13): eyeball Gaussians hidden behind the lids from every view yet more opaque than this draw the
    # lids' shading through LAM's translucent lid Gaussians (rendering without them lightens the lids by up to 40/255):
    # they are skin, not eye (eyes 0.65 / 0.73 -> 0.75 / 0.80). 0 = off: the whole eyeball piece is the eye
    lid_min_opacity: 0.006
  picture_size: 320         # pixels per view of data/08_reporting/<avatar>/regions.png
