"""What the viewer draws: an avatar's Gaussians at one timestep as viser splat arrays, and its groups.

Pure NumPy over the project's own transforms: positions, rotations and scales come from
:func:`faceparts_pipeline.globalize.globalize` and :func:`faceparts_pipeline.render.splats.splats_from_table`
(the renderer's activation), colour is SH band 0 (``0.5 + C0 * f_dc``). viser stores covariances
as float16, which loses millimetre-sized Gaussians of a head in metres, so every avatar is shown in
a display frame: its head centre at the origin and its height (crown to chin) ``DISPLAY_SIZE`` units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.framing import HeadFrame, head_frame
from faceparts_pipeline.render.pictures import categorical_colours
from faceparts_pipeline.render.splats import splats_from_table
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segment_key
from faceparts_pipeline.segment.cluster import NOISE

DISPLAY_SIZE = 4.0  # head height in display units: covariances stay in float16's normal range
UNSEGMENTED = "unsegmented"


@dataclass(frozen=True)
class DisplayFrame:
    """Avatar coordinates -> display coordinates: ``(x - centre) * scale``; ``up`` / ``front`` for the camera."""

    centre: np.ndarray
    scale: float
    up: np.ndarray
    front: np.ndarray

    @classmethod
    def of_head(cls, frame: HeadFrame) -> DisplayFrame:
        return cls(frame.centre, DISPLAY_SIZE / max(frame.size, 1e-12), frame.up, frame.front)

    def to_display(self, points: np.ndarray) -> np.ndarray:
        """Avatar-space points ``(N, 3)`` in display units."""
        return ((np.asarray(points, dtype=np.float64) - self.centre) * self.scale).astype(np.float32)


def display_frame(rig: Rig | None, table: pd.DataFrame) -> DisplayFrame:
    """The display frame of an avatar, measured like every picture of the project (:func:`head_frame`)."""
    return DisplayFrame.of_head(head_frame(rig, None if rig is not None else table))


@dataclass(frozen=True)
class SplatArrays:
    """The four arrays of ``viser``'s Gaussian-splat node, in display units."""

    centers: np.ndarray  # (N, 3) float32
    covariances: np.ndarray  # (N, 3, 3) float32
    rgbs: np.ndarray  # (N, 3) float32 in 0..1
    opacities: np.ndarray  # (N, 1) float32 in 0..1

    def __len__(self) -> int:
        return int(self.centers.shape[0])

    def subset(self, index: np.ndarray, rgbs: np.ndarray | None = None) -> SplatArrays:
        """Some of the Gaussians, optionally in other colours (``(len(index), 3)`` or one RGB)."""
        colours = self.rgbs[index] if rgbs is None else np.broadcast_to(np.asarray(rgbs, np.float32), (len(index), 3))
        return SplatArrays(self.centers[index], self.covariances[index], colours, self.opacities[index])


def splat_arrays(table: pd.DataFrame, rig: Rig | None, timestep: int, frame: DisplayFrame) -> SplatArrays:
    """The avatar's Gaussians at ``timestep`` (its rig posed there), ready for ``add_gaussian_splats``."""
    splats = splats_from_table(globalize(table, rig, timestep))
    w, x, y, z = (splats.quats.numpy().astype(np.float64)).T
    rot = np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )  # (N, 3, 3): R @ v rotates a local axis into the world
    scales = splats.scales.numpy().astype(np.float64) * frame.scale
    covariances = np.einsum("nij,nj,nkj->nik", rot, scales**2, rot).astype(np.float32)
    rgbs = np.clip(0.5 + gt.SH_C0 * splats.sh[:, 0].numpy(), 0.0, 1.0).astype(np.float32)
    opacities = splats.opacities.numpy().astype(np.float32)[:, None]
    return SplatArrays(frame.to_display(splats.means.numpy()), covariances, rgbs, opacities)


@dataclass(frozen=True)
class Group:
    """Gaussians shown, hidden or tinted together: a segment, or a part of a transfer preview."""

    key: str  # segment id (``c2_s1``), or a preview part
    name: str  # semantic name (``beard``)
    index: np.ndarray  # rows of the avatar's table
    colour: tuple[float, float, float]

    @property
    def count(self) -> int:
        return len(self.index)


def segment_groups(segments: pd.DataFrame, clusters: pd.DataFrame, num_gaussians: int) -> list[Group]:
    """The avatar's segments as groups of its table's rows, in the catalog's order (noise left out last).

    ``clusters`` is the segment pipeline's ``{avatar}.clusters`` (channel and cluster of every
    Gaussian, in point-cloud order): the segment of a Gaussian is ``c<channel>_s<cluster>``.
    """
    if len(clusters) != num_gaussians:
        raise ValueError(
            f"clusters table has {len(clusters)} rows but the avatar has {num_gaussians} Gaussians: "
            "the segments are stale, rerun `kedro run --pipelines=segment`"
        )
    channel, cluster = clusters["channel"].to_numpy(), clusters["cluster"].to_numpy()
    keys = np.array([segment_key(c, k) if k != NOISE else "" for c, k in zip(channel, cluster, strict=True)], dtype=object)
    colours = categorical_colours(len(segments))
    groups = [
        Group(str(row.segment_id), str(row.name), np.flatnonzero(keys == row.segment_id), colours[i])
        for i, row in enumerate(segments.itertuples(index=False))
    ]
    rest = np.flatnonzero(~np.isin(keys, [g.key for g in groups]))
    if len(rest):
        groups.append(Group(UNSEGMENTED, UNSEGMENTED, rest, (0.6, 0.6, 0.6)))
    return groups


def whole_group(num_gaussians: int) -> list[Group]:
    """One group of every Gaussian (an avatar without segments)."""
    return [Group("all", "all Gaussians", np.arange(num_gaussians), (0.6, 0.6, 0.6))]


def region_colours(gaussian_regions: pd.DataFrame, num_gaussians: int, regions: list[str]) -> np.ndarray:
    """Per-Gaussian RGB by face region (``{avatar}.gaussian_regions``), in the order of ``regions``."""
    labels = np.full(num_gaussians, "", dtype=object)
    labels[gaussian_regions["gaussian"].to_numpy()] = gaussian_regions["region"].to_numpy()
    palette = dict(zip(regions, categorical_colours(len(regions)), strict=True))
    rgb = np.full((num_gaussians, 3), 0.6, dtype=np.float32)
    for name, colour in palette.items():
        rgb[labels == name] = colour
    return rgb
