"""The face-region vocabulary (docs/architecture.md, "Real heads, cameras, regions").

Demo rigs, FLAME masks and landmark-derived regions all use these names, so one semantic map
(``segment.semantic.regions``) names segments on every kind of head. Production code and the demo
generator both import it from here.
"""

from __future__ import annotations

# The vocabulary, in the order tables and pictures list it.
REGIONS: tuple[str, ...] = (
    "scalp",
    "forehead",
    "left_brow",
    "right_brow",
    "left_eye",
    "right_eye",
    "nose",
    "left_cheek",
    "right_cheek",
    "mustache_zone",
    "lips",
    "beard_zone",
    "left_ear",
    "right_ear",
    "neck",
    "clothing",
    "skin",
)

# The same names in the order regions are assigned: a later region takes a face from an earlier one
# (the demo head's regions and the landmark rules alike).
REGION_ORDER = [
    "skin",
    "forehead",
    "left_cheek",
    "right_cheek",
    "beard_zone",
    "mustache_zone",
    "lips",
    "nose",
    "left_brow",
    "right_brow",
    "scalp",
    "left_ear",
    "right_ear",
    "neck",
    "clothing",
    "left_eye",
    "right_eye",
]
