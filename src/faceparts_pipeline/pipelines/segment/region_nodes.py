"""Thin nodes over :mod:`faceparts_pipeline.regions`: find an avatar's regions, hand them to the rig, score them.

Parameters: ``regions`` (``parameters_regions.yml``), parsed into
:class:`~faceparts_pipeline.regions.settings.RegionSettings`.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.regions import (
    REGIONS,
    face_areas,
    gaussian_regions,
    region_iou,
    regions_picture,
    regions_table,
    result_from_table,
    rig_with_regions,
)
from faceparts_pipeline.regions.settings import find_regions_from_params
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)


def find_avatar_regions(
    point_cloud: pd.DataFrame, rig: Rig | None, params: Mapping[str, Any] | None = None
) -> tuple[pd.DataFrame, pd.DataFrame, PILImage.Image]:
    """Regions of one avatar (per face of a rigged avatar, per Gaussian of a plain capture), the region of every
    Gaussian (by position for those far from their bound face: LAM's hair and shoulders), and their picture."""
    result, s = find_regions_from_params(point_cloud, rig, params)
    avatar = point_cloud.attrs.get(gt.ATTR_AVATAR, "avatar")
    picture = regions_picture(point_cloud, rig, result, size=s.picture_size, title=f"{avatar}: regions")
    per_gaussian = pd.DataFrame(
        {
            "gaussian": np.arange(len(point_cloud), dtype=np.int64),
            "region": pd.Categorical(gaussian_regions(point_cloud, result, by_position=True), categories=list(REGIONS)),
        }
    )
    return regions_table(result), per_gaussian, picture


def rig_with_avatar_regions(rig: Rig | None, regions: pd.DataFrame) -> Rig | None:
    """The rig carrying the found regions (so the catalog names segments by them); a plain capture has none."""
    if rig is None:
        return None
    result = result_from_table(regions, "regions table")
    if result.kind != "face":
        raise ValueError(f"regions table: expected one row per rig face ('face' column), found '{result.kind}' rows")
    return rig_with_regions(rig, result.labels)


def region_scores(regions: pd.DataFrame, rig: Rig | None) -> dict[str, float]:
    """:func:`score_avatar_regions` as ``{region: IoU}`` for the JSON report and MLflow (empty without rig regions)."""
    table = score_avatar_regions(regions, rig)
    return {str(r): float(v) for r, v in zip(table["region"], table["iou"], strict=True)}


def score_avatar_regions(regions: pd.DataFrame, rig: Rig | None) -> pd.DataFrame:
    """Area-weighted IoU of the landmark regions against the rig's own regions, per region the rig has (empty where
    it has none): how well the landmarks would do without them."""
    columns = ["region", "iou"]
    if rig is None or not rig.regions:
        return pd.DataFrame(columns=columns)
    result = result_from_table(regions, "regions table")
    from_rig = result.origin == "rig"
    if result.kind != "face" or not from_rig.any():
        return pd.DataFrame(columns=columns)
    own = np.where(from_rig, result.labels, "skin")  # the rig's regions (sides already checked), the rest skin
    names = [n for n in REGIONS if (result.labels[from_rig] == n).any()]
    scores = region_iou(result.landmark_labels, own, face_areas(rig), names)
    log.info("regions: landmark regions vs the rig's own, IoU %s", {k: round(v, 2) for k, v in scores.items()})
    return pd.DataFrame({"region": list(scores), "iou": list(scores.values())})
