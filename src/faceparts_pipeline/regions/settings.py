"""The ``regions`` parameters, validated into the keyword arguments of :func:`find_regions`.

Shared by the segment pipeline (which finds and stores each avatar's regions) and the sweep (which
finds them again for its split variants).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import pandas as pd

from faceparts_pipeline.regions.find import REGIONS, RIG_REGION_MAP, RegionResult, find_regions
from faceparts_pipeline.regions.grow import GrowRules
from faceparts_pipeline.rig import Rig

KEYS = {"views", "image_size", "distance", "use_rig_regions", "rig_region_map", "rules", "picture_size"}


def region_settings(params: Mapping[str, Any] | None) -> dict[str, Any]:
    """Validated region parameters; errors name the parameter and what it should hold."""
    params = dict(params or {})
    unknown = set(params) - KEYS
    if unknown:
        raise ValueError(f"regions parameters: unknown key(s) {sorted(unknown)}; expected some of {sorted(KEYS)}")
    fields = {f.name for f in dataclasses.fields(GrowRules)}
    rules = dict(params.get("rules") or {})
    if set(rules) - fields:
        raise ValueError(
            f"regions parameter 'rules': unknown rule(s) {sorted(set(rules) - fields)}; expected some of {sorted(fields)}"
        )
    extra = dict(params.get("rig_region_map") or {})
    bad = {k: v for k, v in extra.items() if v is not None and v not in REGIONS}
    if bad:
        raise ValueError(f"regions parameter 'rig_region_map': expected region names from {list(REGIONS)} or null, found {bad}")
    views = params.get("views")
    if views is not None and (not isinstance(views, Mapping) or not views or any(len(v) != 2 for v in views.values())):
        raise ValueError(f"regions parameter 'views': expected {{name: [yaw, pitch]}}, found {views!r}")
    return {
        "views": {str(k): (float(v[0]), float(v[1])) for k, v in views.items()} if views else None,
        "size": int(params.get("image_size", 512)),
        "distance": float(params.get("distance", 2.6)),
        "use_rig_regions": bool(params.get("use_rig_regions", True)),
        "region_map": {**RIG_REGION_MAP, **extra},
        "rules": GrowRules(**{k: float(v) for k, v in rules.items()}),
        "picture_size": int(params.get("picture_size", 320)),
    }


def find_regions_from_params(
    point_cloud: pd.DataFrame, rig: Rig | None, params: Mapping[str, Any] | None = None
) -> tuple[RegionResult, dict[str, Any]]:
    """:func:`find_regions` with the ``regions`` parameters; also returns the validated settings."""
    s = region_settings(params)
    result = find_regions(
        point_cloud,
        rig,
        views=s["views"],
        size=s["size"],
        distance=s["distance"],
        rules=s["rules"],
        region_map=s["region_map"],
        use_rig_regions=s["use_rig_regions"],
    )
    return result, s
