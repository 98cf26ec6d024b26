"""A test bed of facial-hair styles grown on real heads, with known truth (issue 25, item 1)."""

from faceparts_pipeline.testbed.catalogue import COLOURS, STYLES, Style, parse_variant, variant_name
from faceparts_pipeline.testbed.grow import GrownHead, grow_style, grow_styles, variant_seed
from faceparts_pipeline.testbed.masks import find_face_landmarks

__all__ = [
    "COLOURS",
    "STYLES",
    "GrownHead",
    "Style",
    "find_face_landmarks",
    "grow_style",
    "grow_styles",
    "parse_variant",
    "variant_name",
    "variant_seed",
]
