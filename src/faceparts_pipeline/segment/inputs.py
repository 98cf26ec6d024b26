"""What the disentangler reads: the avatar in world space at one timestep, and its feature table.

Shared by the segment and sweep pipelines (each pipeline's nodes stay its own).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.parameters import SettingsError
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.features import FEATURE_NAMES, INPUT_COLUMNS, gaussian_features, normalized_positions
from faceparts_pipeline.segment.settings import segment_settings
from faceparts_pipeline.segment.train import PARAMS_FILE


def globalize_avatar(gaussians: pd.DataFrame, rig: Rig | None, params: Mapping[str, Any]) -> pd.DataFrame:
    """Gaussians in world space at ``segment.timestep`` (null: the rig's neutral timestep).

    A plain 3DGS capture (no binding, no rig) is already global: it passes through unchanged.
    """
    if rig is None:
        return globalize(gaussians, None, 0)
    timestep = segment_settings(params).timestep
    timestep = rig.neutral_timestep if timestep is None else timestep
    if not 0 <= timestep < rig.num_timesteps:
        raise SettingsError(PARAMS_FILE, "segment.timestep", f"0..{rig.num_timesteps - 1} or null", timestep)
    return globalize(gaussians, rig, timestep)


def build_features(global_gaussians: pd.DataFrame) -> pd.DataFrame:
    """Normalised centres (u, v, w) and the 56 targets, one row per Gaussian."""
    xyz = normalized_positions(global_gaussians)
    targets = gaussian_features(global_gaussians)
    table = pd.DataFrame(np.concatenate([xyz, targets], axis=1), columns=INPUT_COLUMNS + FEATURE_NAMES)
    table.attrs = {gt.ATTR_AVATAR: global_gaussians.attrs.get(gt.ATTR_AVATAR, "")}
    return table


def regions_of_gaussians(point_cloud: pd.DataFrame, rig: Rig | None, params: Any = None) -> np.ndarray:
    """The face region of every Gaussian, found as the segment pipeline's ``find_regions`` node finds them
    (``params``: the ``regions`` block, or its settings), for pipelines that need the regions without storing them."""
    from faceparts_pipeline.regions import gaussian_regions  # noqa: PLC0415 (MediaPipe is heavy to import)
    from faceparts_pipeline.regions.settings import find_regions_from_params  # noqa: PLC0415

    result, _ = find_regions_from_params(point_cloud, rig, params)
    return gaussian_regions(point_cloud, result, by_position=True)
