"""Render the evaluation set: every original avatar once per (timestep, view), every edited one too.

Original and edited avatars share cameras and timesteps (the target's rig drives both), so any
difference a face model sees comes from the transferred segment.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from faceparts_pipeline.evaluate.protocol import TRANSFER, frame_key
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.framing import frame_from_params, framed_views
from faceparts_pipeline.render.pictures import avatar_splats, spread_timesteps
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segments_table
from faceparts_pipeline.swap.transfer import check_topology, merge_segment


def evaluation_cameras(rig: Rig | None, table: pd.DataFrame | None, settings: dict[str, Any]) -> dict[str, Camera]:
    """The protocol's views (yaw, pitch in degrees) around one avatar's head, at the protocol's image size."""
    frame = frame_from_params(rig, table, settings)
    return framed_views(frame, settings["views"], int(settings["image_size"]), float(settings["distance"]))


def evaluation_timesteps(rig: Rig, count: int) -> list[int]:
    """``count`` timestamps spread over the rig's motion (paper: 20)."""
    return spread_timesteps(rig.num_timesteps, count)


class _LazyFrames:
    """Renders one frame per call, in whatever order the frames are asked for, keeping the last
    avatar's splats (and the last merged avatar) so consecutive frames of one timestep share them."""

    def __init__(
        self, build: Callable[[str], tuple[pd.DataFrame, Rig]], cameras: dict[str, dict[str, Camera]], background, total: int
    ):
        self._build, self._cameras, self._background = build, cameras, background
        self._avatar_key: str | None = None
        self._avatar: tuple[pd.DataFrame, Rig] | None = None
        self._splats_key: tuple[str, int] | None = None
        self._splats = None
        self._total, self._bar = total, None

    def frame(self, folder: str, timestep: int, view: str) -> np.ndarray:
        if self._bar is None:
            self._bar = tqdm(total=self._total, desc="evaluate: rendering", unit="frame")
        if self._avatar_key != folder:
            self._avatar_key, self._avatar = folder, self._build(folder)
        if self._splats_key != (folder, timestep):
            table, rig = self._avatar
            self._splats_key, self._splats = (folder, timestep), avatar_splats(table, rig, timestep)
        image = render(self._splats, self._cameras[folder][view], self._background).to_uint8()
        self._bar.update()
        if self._bar.n >= self._total:
            self._bar.close()
        return image


def render_evaluation_set(
    plan: list[dict[str, Any]],
    avatar: Callable[[str], dict[str, Any]],
    settings: dict[str, Any],
    originals: list[str] | None = None,
) -> dict[str, Callable[[], np.ndarray]]:
    """RGB uint8 renders, each behind a loader, keyed ``original/<avatar>/t<t>_<view>`` and ``edited/<pair>/t<t>_<view>``.

    ``avatar(id)`` returns that avatar's ``point_cloud``, ``rig``, ``segments`` and ``segment_gaussians``.
    Frames are rendered when asked for (Kedro's lazy saving writes them one by one, so a paper-sized
    set never sits in memory), and each original once however many pairs use it. ``originals``
    limits which unmodified avatars are rendered (default: every source and target of ``plan``);
    of a source outside it only ``rig`` and ``segment_gaussians`` are asked for.
    """
    background = tuple(float(c) for c in settings["background"])
    pairs = {f"edited/{p['name']}": p for p in plan if p["kind"] == TRANSFER}
    if originals is None:
        originals = list(dict.fromkeys([a for p in plan for a in (p["source"], p["target"])]))
    for pair in pairs.values():
        check_topology(avatar(pair["source"])["rig"], avatar(pair["target"])["rig"], pair["source"], pair["target"])

    def build(folder: str) -> tuple[pd.DataFrame, Rig]:
        if folder.startswith("original/"):
            data = avatar(folder.split("/", 1)[1])
            return data["point_cloud"], data["rig"]
        pair = pairs[folder]
        src, tgt = avatar(pair["source"]), avatar(pair["target"])
        segment = segments_table(src["segment_gaussians"], pair["segments"], pair["source"])
        edited = merge_segment(tgt["point_cloud"], segment, settings["strategy"], int(settings["n"]), float(settings["o"]))
        return edited.merged, tgt["rig"]

    folders = {f"original/{a}": a for a in originals} | {folder: p["target"] for folder, p in pairs.items()}
    owners = list(dict.fromkeys(folders.values()))
    steps = {a: evaluation_timesteps(avatar(a)["rig"], int(settings["timesteps"])) for a in owners}
    # the target's head frame places the cameras of its original and of every edit of it
    framing = {a: evaluation_cameras(avatar(a)["rig"], avatar(a)["point_cloud"], settings) for a in owners}
    cameras = {folder: framing[owner] for folder, owner in folders.items()}
    keys = {
        frame_key(folder, t, view): (folder, t, view)
        for folder, owner in folders.items()
        for t in steps[owner]
        for view in settings["views"]
    }
    frames = _LazyFrames(build, cameras, background, len(keys))
    return {key: partial(frames.frame, *where) for key, where in keys.items()}
