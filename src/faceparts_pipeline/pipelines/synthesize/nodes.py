"""Thin nodes over :mod:`faceparts_pipeline.demo`."""

from __future__ import annotations

import logging
from typing import Any

import pandas as pd

from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)


def synthesize_demo_avatar(params: dict[str, Any], *, avatar_id: str, index: int) -> tuple[pd.DataFrame, Rig, pd.DataFrame]:
    """Generate one demo avatar: its Gaussians (bound to the rig), its rig and its true parts."""
    avatar = synthesize_avatar(
        avatar_id,
        index,
        num_gaussians=int(params["gaussians_per_avatar"]),
        num_timesteps=int(params["timesteps"]),
        seed=int(params["seed"]),
    )
    counts = avatar.ground_truth["part"].value_counts()
    log.info(
        "%s: %d Gaussians on %d faces x %d timesteps; beard=%s mustache=%s; parts %s",
        avatar_id,
        len(avatar.gaussians),
        avatar.rig.num_faces,
        avatar.rig.num_timesteps,
        avatar.appearance.has_beard,
        avatar.appearance.has_mustache,
        counts[counts > 0].to_dict(),
    )
    return avatar.gaussians, avatar.rig, avatar.ground_truth
