"""Render the evaluation set: every original avatar once per (timestep, view), every edited one too.

Original and edited avatars share cameras and timesteps (the target's rig drives both), so any
difference a face model sees comes from the transferred segment.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from faceparts_pipeline.evaluate.protocol import TRANSFER, frame_key
from faceparts_pipeline.render.camera import Camera, orbit_camera
from faceparts_pipeline.render.pictures import avatar_splats, spread_timesteps
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segments_table
from faceparts_pipeline.swap.transfer import check_topology, merge_segment


def evaluation_cameras(settings: dict[str, Any]) -> dict[str, Camera]:
    """The protocol's views (yaw, pitch in degrees) at the protocol's image size."""
    size, distance = int(settings["image_size"]), float(settings["distance"])
    return {name: orbit_camera(float(yaw), float(pitch), distance, size=size) for name, (yaw, pitch) in settings["views"].items()}


def evaluation_timesteps(rig: Rig, count: int) -> list[int]:
    """``count`` timestamps spread over the rig's motion (paper: 20)."""
    return spread_timesteps(rig.num_timesteps, count)


def _render_avatar(
    folder: str,
    table: pd.DataFrame,
    rig: Rig,
    timesteps: list[int],
    cameras: dict[str, Camera],
    background: tuple[float, float, float],
    out: dict[str, np.ndarray],
    bar: tqdm,
) -> None:
    for t in timesteps:
        splats = avatar_splats(table, rig, t)
        for view, camera in cameras.items():
            out[frame_key(folder, t, view)] = render(splats, camera, background).to_uint8()
            bar.update()


def render_evaluation_set(
    plan: list[dict[str, Any]], avatar: Callable[[str], dict[str, Any]], settings: dict[str, Any]
) -> dict[str, np.ndarray]:
    """RGB uint8 renders keyed ``original/<avatar>/t<t>_<view>`` and ``edited/<pair>/t<t>_<view>``.

    ``avatar(id)`` returns that avatar's ``point_cloud``, ``rig``, ``segments`` and ``segment_gaussians``.
    Each original is rendered once however many pairs use it.
    """
    cameras = evaluation_cameras(settings)
    background = tuple(float(c) for c in settings["background"])
    transfers = [p for p in plan if p["kind"] == TRANSFER]
    originals = list(dict.fromkeys([a for p in plan for a in (p["source"], p["target"])]))
    steps = {a: evaluation_timesteps(avatar(a)["rig"], int(settings["timesteps"])) for a in originals}
    total = sum(len(steps[a]) for a in originals) + sum(len(steps[p["target"]]) for p in transfers)
    out: dict[str, np.ndarray] = {}
    with tqdm(total=total * len(cameras), desc="evaluate: rendering", unit="frame") as bar:
        for a in originals:
            data = avatar(a)
            _render_avatar(f"original/{a}", data["point_cloud"], data["rig"], steps[a], cameras, background, out, bar)
        for pair in transfers:
            src, tgt = avatar(pair["source"]), avatar(pair["target"])
            check_topology(src["rig"], tgt["rig"], pair["source"], pair["target"])
            segment = segments_table(src["segment_gaussians"], pair["segments"], pair["source"])
            edited = merge_segment(tgt["point_cloud"], segment, settings["strategy"], int(settings["n"]), float(settings["o"]))
            folder = f"edited/{pair['name']}"
            _render_avatar(folder, edited.merged, tgt["rig"], steps[pair["target"]], cameras, background, out, bar)
    return out
