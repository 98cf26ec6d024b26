"""Render the evaluation set: every original avatar once per (timestep, view), every edited one too.

Original and edited avatars share cameras and timesteps (the target's rig drives both), so any
difference a face model sees comes from the transferred segment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
import torch
from tqdm.auto import tqdm

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.evaluate.protocol import TRANSFER, EvaluateSettings, frame_key
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.edit import Edit, render_edit
from faceparts_pipeline.render.framing import framed_views, head_frame
from faceparts_pipeline.render.pictures import avatar_splats, spread_timesteps
from faceparts_pipeline.render.projection import project_cpu
from faceparts_pipeline.render.renderer import gsplat_available, render
from faceparts_pipeline.render.splats import Splats
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segments_table
from faceparts_pipeline.swap.transfer import check_topology, merge_segment


def evaluation_cameras(rig: Rig | None, table: pd.DataFrame | None, settings: EvaluateSettings) -> dict[str, Camera]:
    """The protocol's views (yaw, pitch in degrees) around one avatar's head, at the protocol's image size."""
    frame = head_frame(rig, table, settings.up, settings.front)
    protocol = settings.protocol
    return framed_views(frame, protocol.views, protocol.image_size, protocol.distance)


def evaluation_timesteps(rig: Rig, count: int) -> list[int]:
    """``count`` timestamps spread over the rig's motion (paper: 20)."""
    return spread_timesteps(rig.num_timesteps, count)


@dataclass(frozen=True)
class _Edited:
    """An edited avatar as its target plus the transfer: what :func:`render_edit` needs."""

    target: str  # the original's folder, ``original/<avatar>``
    merged: pd.DataFrame
    segment: pd.DataFrame
    kept: np.ndarray
    overlap: bool


class _LazyFrames:
    """Renders one frame per call, in whatever order the frames are asked for.

    On the CPU an edited frame is its target's original frame with only the tiles the transfer touches
    composited again (:mod:`faceparts_pipeline.render.edit`; pixel for pixel what a full render gives),
    so each original frame is rendered once, kept (uint8) until its last edit and its own key have used
    it, and never rendered twice. An original's splats are kept for each timestep (every pair of its
    target and every view reuse them; memory: timesteps x Gaussians x ~60 floats).
    With gsplat on CUDA, every frame is rendered whole as before.
    """

    def __init__(self, build: Callable[[str], tuple[pd.DataFrame, Rig] | _Edited], rigs: dict[str, Rig],
                 cameras: dict[str, dict[str, Camera]], background, uses: dict[tuple[str, int, str], int]):  # fmt: skip
        self._build, self._rigs, self._cameras, self._background = build, rigs, cameras, background
        self._incremental = not gsplat_available()
        self._avatars: dict[str, tuple[pd.DataFrame, Rig] | _Edited] = {}
        self._splats: dict[tuple[str, int], Splats] = {}
        self._original_splats: dict[tuple[str, int], Splats] = {}  # a render node renders one target's timesteps
        self._originals: dict[tuple[str, int, str], np.ndarray] = {}  # uint8 frames still to be used
        # how many more times each original frame is needed (only by its own key when edits render whole)
        self._uses = dict(uses) if self._incremental else dict.fromkeys(uses, 1)
        self._total, self._bar = sum(uses.values()), None  # every key once

    def _avatar(self, folder: str):
        if folder not in self._avatars:
            self._avatars = {folder: self._build(folder)}  # one avatar at a time
        return self._avatars[folder]

    def _splats_of(self, key: str, table: pd.DataFrame, rig: Rig, timestep: int) -> Splats:
        """Splats of ``key``'s avatar at ``timestep``: an original's are kept for every timestep (each pair
        of its target uses them again: frames come pair by pair), an edit's segment only for the last few."""
        if key.startswith("original/"):
            if (key, timestep) not in self._original_splats:
                self._original_splats[(key, timestep)] = avatar_splats(table, rig, timestep)
            return self._original_splats[(key, timestep)]
        if (key, timestep) not in self._splats:
            self._splats[(key, timestep)] = avatar_splats(table, rig, timestep)
            while len(self._splats) > 4:
                self._splats.pop(next(iter(self._splats)))
        return self._splats[(key, timestep)]

    def _original(self, folder: str, timestep: int, view: str) -> tuple[np.ndarray, Splats]:
        """The original frame (rendered at most once) and its splats; counts one use of the frame."""
        table, rig = self._build(folder)  # an original's tables (cheap: no merge)
        splats = self._splats_of(folder, table, rig, timestep)
        key = (folder, timestep, view)
        image = self._originals.get(key)
        if image is None:
            image = render(splats, self._cameras[folder][view], self._background).to_uint8()
            self._bar_update()
        self._uses[key] = self._uses.get(key, 1) - 1
        if self._uses[key] > 0:
            self._originals[key] = image
        else:
            self._originals.pop(key, None)
        return image, splats

    def _bar_update(self) -> None:
        if self._bar is None:
            self._bar = tqdm(total=self._total, desc="evaluate: rendering", unit="frame")
        self._bar.update()
        if self._bar.n >= self._total:
            self._bar.close()

    def frame(self, folder: str, timestep: int, view: str) -> np.ndarray:
        if folder.startswith("original/"):
            return self._original(folder, timestep, view)[0]
        edited = self._avatar(folder)
        camera = self._cameras[folder][view]
        rig = self._rigs[edited.target]
        if not self._incremental:
            image = render(self._splats_of(folder, edited.merged, rig, timestep), camera, self._background).to_uint8()
        else:
            base, splats = self._original(edited.target, timestep, view)
            opacities = None
            if edited.overlap:  # the kept Gaussians' opacities as the merged table has them (dimmed where received)
                opacities = splats.opacities.numpy().copy()
                logits = edited.merged[gt.OPACITY].to_numpy(np.float32)[: int(edited.kept.sum())]
                opacities[edited.kept] = torch.sigmoid(torch.from_numpy(logits.copy())).numpy()
            added = self._splats_of(folder, edited.segment, rig, timestep)
            change = Edit(edited.kept, added, opacities)
            image, _ = render_edit(project_cpu(splats, camera), base, change, camera, self._background)
        self._bar_update()
        return image


def render_evaluation_set(
    plan: list[dict[str, Any]],
    avatar: Callable[[str], dict[str, Any]],
    settings: EvaluateSettings,
    originals: list[str] | None = None,
) -> dict[str, Callable[[], np.ndarray]]:
    """RGB uint8 renders, each behind a loader, keyed ``original/<avatar>/t<t>_<view>`` and ``edited/<pair>/t<t>_<view>``.

    ``avatar(id)`` returns that avatar's ``point_cloud``, ``rig``, ``segments`` and ``segment_gaussians``.
    Frames are rendered when asked for (Kedro's lazy saving writes them one by one, so a paper-sized
    set never sits in memory), and each original once however many pairs use it. ``originals``
    limits which unmodified avatars are rendered (default: every source and target of ``plan``);
    of a source outside it only ``rig`` and ``segment_gaussians`` are asked for.
    """
    background, protocol = settings.background, settings.protocol
    pairs = {f"edited/{p['name']}": p for p in plan if p["kind"] == TRANSFER}
    if originals is None:
        originals = list(dict.fromkeys([a for p in plan for a in (p["source"], p["target"])]))
    for pair in pairs.values():
        check_topology(avatar(pair["source"])["rig"], avatar(pair["target"])["rig"], pair["source"], pair["target"])

    def build(folder: str) -> tuple[pd.DataFrame, Rig] | _Edited:
        if folder.startswith("original/"):
            data = avatar(folder.split("/", 1)[1])
            return data["point_cloud"], data["rig"]
        pair = pairs[folder]
        src, tgt = avatar(pair["source"]), avatar(pair["target"])
        segment = segments_table(src["segment_gaussians"], pair["segments"], pair["source"])
        edited = merge_segment(tgt["point_cloud"], segment, settings.strategy, settings.n, settings.o)
        added = edited.merged.iloc[edited.transferred].reset_index(drop=True)
        added.attrs = dict(edited.merged.attrs)
        overlap = settings.strategy == "overlap"
        return _Edited(f"original/{pair['target']}", edited.merged, added, edited.kept, overlap)

    folders = {f"original/{a}": a for a in originals} | {folder: p["target"] for folder, p in pairs.items()}
    owners = list(dict.fromkeys(folders.values()))
    steps = {a: evaluation_timesteps(avatar(a)["rig"], protocol.timesteps) for a in owners}
    # the target's head frame places the cameras of its original and of every edit of it
    framing = {a: evaluation_cameras(avatar(a)["rig"], avatar(a)["point_cloud"], settings) for a in owners}
    cameras = {folder: framing[owner] for folder, owner in folders.items()}
    keys = {
        frame_key(folder, t, view): (folder, t, view)
        for folder, owner in folders.items()
        for t in steps[owner]
        for view in protocol.views
    }
    uses: dict[tuple[str, int, str], int] = {}
    for folder, t, view in keys.values():  # an original frame serves its own key and every edit of its avatar
        where = (f"original/{folders[folder]}", t, view)
        uses[where] = uses.get(where, 0) + 1
    rigs = {f"original/{a}": avatar(a)["rig"] for a in originals}
    frames = _LazyFrames(build, rigs, cameras, background, uses)
    return {key: partial(frames.frame, *where) for key, where in keys.items()}
