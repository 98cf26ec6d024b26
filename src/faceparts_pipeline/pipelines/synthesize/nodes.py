"""Thin nodes over :mod:`faceparts_pipeline.demo` and :mod:`faceparts_pipeline.render.pictures`."""

from __future__ import annotations

import logging
from typing import Any

import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import demo_settings, synthesize_avatar
from faceparts_pipeline.render.framing import animation_camera, cameras_from_params, render_settings
from faceparts_pipeline.render.pictures import animation_frames, avatar_sheets, spread_timesteps
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)


def synthesize_demo_avatar(params: dict[str, Any], *, avatar_id: str, index: int) -> tuple[pd.DataFrame, Rig, pd.DataFrame]:
    """Generate one demo avatar: its Gaussians (bound to the rig), its rig and its true parts."""
    settings = demo_settings(params)
    avatar = synthesize_avatar(
        avatar_id, index, num_gaussians=settings.gaussians_per_avatar, num_timesteps=settings.timesteps, seed=settings.seed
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


def draw_demo_avatar(
    gaussians: pd.DataFrame, rig: Rig, ground_truth: pd.DataFrame, params: dict[str, Any]
) -> tuple[PILImage.Image, PILImage.Image, list[PILImage.Image]]:
    """Contact sheet, ground-truth part sheet with legend, and the rig's motion as an animation."""
    avatar = gaussians.attrs.get(gt.ATTR_AVATAR, "")
    settings = render_settings(params)
    timesteps = spread_timesteps(rig.num_timesteps, settings.sheet_timesteps)
    sheet, parts = avatar_sheets(
        gaussians,
        rig,
        cameras_from_params(rig, gaussians, settings),
        timesteps,
        labels=ground_truth["part"].astype(str).to_numpy(),
        title=avatar,
    )
    frames = animation_frames(gaussians, rig, animation_camera(rig, gaussians, settings), caption=avatar)
    log.info("%s: drew %d x %d contact sheets and a %d-frame animation", avatar, len(timesteps), len(settings.views), len(frames))
    return sheet, parts, frames
