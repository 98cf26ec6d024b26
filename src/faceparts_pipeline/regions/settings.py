"""The ``regions`` parameters (``parameters_regions.yml``) as :class:`RegionSettings`, and :func:`find_regions` with them.

Shared by the segment pipeline (which finds and stores each avatar's regions) and the sweep (which
finds them again for its split variants).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import pandas as pd

from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.regions.find import REGIONS, RIG_REGION_MAP, RegionResult, find_regions
from faceparts_pipeline.regions.grow import GrowRules
from faceparts_pipeline.regions.landmarks import DEFAULT_DISTANCE, DEFAULT_SIZE, DEFAULT_VIEWS
from faceparts_pipeline.rig import Rig

PARAMS_FILE = "parameters_regions.yml"


def _region_names(mapping: Mapping[str, str | None]) -> bool:
    return all(v is None or v in REGIONS for v in mapping.values())


@dataclass(frozen=True)
class RegionSettings:
    """How the face regions are found: the views MediaPipe looks from, the rig's own regions, the growth rules."""

    views: dict[str, tuple[float, float]] = setting(DEFAULT_VIEWS, check=bool, expected="{name: [yaw, pitch]}, at least one")
    image_size: int = setting(DEFAULT_SIZE, ge=1)  # pixels of those renders
    distance: float = setting(DEFAULT_DISTANCE, gt=0)  # camera distance in head sizes
    use_rig_regions: bool = setting(True)  # false: landmarks only
    # more rig region names -> vocabulary names (null: leave to the landmarks)
    rig_region_map: dict[str, str | None] = setting(
        {}, check=_region_names, expected=f"a mapping of rig region names to region names from {list(REGIONS)} or null"
    )
    rules: GrowRules = setting(GrowRules())
    picture_size: int = setting(320, ge=1)  # pixels per view of the regions picture

    @property
    def region_map(self) -> dict[str, str | None]:
        """The rig region names the regions take over: the built-in map, then ``rig_region_map``."""
        return {**RIG_REGION_MAP, **self.rig_region_map}


def region_settings(params: Mapping[str, Any] | RegionSettings | None) -> RegionSettings:
    """The ``regions`` block as :class:`RegionSettings` (settings already parsed pass through)."""
    if isinstance(params, RegionSettings):
        return params
    return from_mapping(RegionSettings, params, PARAMS_FILE, "regions")


def find_regions_from_params(
    point_cloud: pd.DataFrame, rig: Rig | None, params: Mapping[str, Any] | RegionSettings | None = None
) -> tuple[RegionResult, RegionSettings]:
    """:func:`find_regions` with the ``regions`` parameters; also returns the parsed settings."""
    s = region_settings(params)
    result = find_regions(
        point_cloud,
        rig,
        views=s.views,
        size=s.image_size,
        distance=s.distance,
        rules=s.rules,
        region_map=s.region_map,
        use_rig_regions=s.use_rig_regions,
    )
    return result, s
