"""Named face regions for every avatar, from the rig's own regions and MediaPipe landmarks lifted onto the head."""

from faceparts_pipeline.regions.find import (
    REGIONS,
    RIG_REGION_MAP,
    RegionResult,
    face_areas,
    find_regions,
    gaussian_regions,
    region_iou,
    regions_table,
    result_from_table,
    rig_labels,
    rig_with_regions,
)
from faceparts_pipeline.regions.grow import GrowRules
from faceparts_pipeline.regions.landmarks import DEFAULT_VIEWS, FaceLandmarker
from faceparts_pipeline.regions.picture import REGION_COLOURS, regions_picture
from faceparts_pipeline.regions.settings import region_settings

__all__ = [
    "DEFAULT_VIEWS",
    "REGIONS",
    "REGION_COLOURS",
    "RIG_REGION_MAP",
    "FaceLandmarker",
    "GrowRules",
    "RegionResult",
    "face_areas",
    "find_regions",
    "gaussian_regions",
    "region_iou",
    "region_settings",
    "regions_picture",
    "regions_table",
    "result_from_table",
    "rig_labels",
    "rig_with_regions",
]
