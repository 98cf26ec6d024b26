"""How much of each Gaussian the renders show: the share of its footprint that reaches the image, per view.

A Gaussian's weight at a pixel is what it adds to that pixel's colour (alpha x transmittance, front to
back as :mod:`faceparts_pipeline.render.rasterize` composites); summed over the image and divided by its
whole footprint (opacity x 2 pi / sqrt(det conic), the integral of its alpha) that is the share of it the
view shows: about 1 for a splat on the outside, about 0 for one hidden behind others. Hand-written for the
same reason as the rasteriser (no CPU library composites Gaussians), with per-Gaussian sums instead of
per-pixel colours; tiles run one after another because they add into the same per-Gaussian sums. The ground
truth of the real heads is voted with the same kernel, per polygon label.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd

from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.framing import framed_camera, head_frame
from faceparts_pipeline.render.projection import project_cpu
from faceparts_pipeline.render.rasterize import MAX_ALPHA, MIN_ALPHA, MIN_TRANSMITTANCE, TILE, bin_gaussians
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.render.splats import Splats, splats_from_table
from faceparts_pipeline.rig import Rig


@numba.njit(cache=True)
def composite_votes(
    offsets, ids, xy, conic, radius, opacity, width, height, tile, inside, rule_ok, polygon_label, default, n_labels
):
    """``(N, n_labels)``: each screen Gaussian's weights (alpha x transmittance), composited front to back as the
    renderer does, summed per label: at each pixel the weight goes to the label of the last of the ``inside`` masks
    (polygons, ``(P, H, W)``) holding that pixel whose rule the Gaussian meets (``rule_ok``, ``(N, P)``), else to
    ``default``. With no masks, one label: each Gaussian's summed weight over the image. The ground-truth script
    (``ground_truth/real_heads``) labels with polygons; :func:`shown_share` sums with none."""
    votes = np.zeros((xy.shape[0], n_labels))
    tiles_x = (width + tile - 1) // tile
    tiles_y = (height + tile - 1) // tile
    trans = np.ones((tile, tile))
    for t in range(tiles_x * tiles_y):
        x0, y0 = (t % tiles_x) * tile, (t // tiles_x) * tile
        x1, y1 = min(x0 + tile, width), min(y0 + tile, height)
        trans[:, :] = 1.0
        live = (x1 - x0) * (y1 - y0)
        for k in range(offsets[t], offsets[t + 1]):
            if live == 0:
                break
            g = ids[k]
            gx, gy, r = xy[g, 0], xy[g, 1], radius[g]
            # as the rasteriser: below this exponent opacity * exp(power) < MIN_ALPHA, so skip the exp (same pixels)
            cut = np.log(MIN_ALPHA / opacity[g]) - 1e-4 if opacity[g] >= MIN_ALPHA else 1.0
            for py in range(max(y0, int(gy - r)), min(y1, int(gy + r) + 1)):
                dy = py + 0.5 - gy
                for px in range(max(x0, int(gx - r)), min(x1, int(gx + r) + 1)):
                    tr = trans[py - y0, px - x0]
                    if tr < MIN_TRANSMITTANCE:
                        continue
                    dx = px + 0.5 - gx
                    power = -0.5 * (conic[g, 0] * dx * dx + conic[g, 2] * dy * dy) - conic[g, 1] * dx * dy
                    if power > 0.0 or power < cut:
                        continue
                    alpha = min(MAX_ALPHA, opacity[g] * np.exp(power))
                    if alpha < MIN_ALPHA:
                        continue
                    label = default
                    for j in range(inside.shape[0] - 1, -1, -1):
                        if inside[j, py, px] and rule_ok[g, j]:
                            label = polygon_label[j]
                            break
                    if label >= 0:
                        votes[g, label] += alpha * tr
                    tr *= 1.0 - alpha
                    trans[py - y0, px - x0] = tr
                    if tr < MIN_TRANSMITTANCE:
                        live -= 1
    return votes


def footprint_votes(splats: Splats, camera: Camera, masks: np.ndarray | None = None) -> np.ndarray:
    """``(N, 1 + M)``: the share of each Gaussian this camera's image shows outside every mask (column 0) and inside
    mask ``m`` of ``masks`` (``(M, H, W)`` booleans; column ``1 + m``, the last mask holding a pixel wins). Without
    masks, one column: the share shown. 0 for Gaussians behind the camera or off screen."""
    masks = np.zeros((0, camera.height, camera.width), dtype=np.bool_) if masks is None else np.asarray(masks, np.bool_)
    out = np.zeros((len(splats.means), 1 + len(masks)), dtype=np.float64)
    screen = project_cpu(splats, camera)
    if not len(screen.index):
        return out
    xy, radius = screen.xy.astype(np.float32), screen.radius.astype(np.float32)
    order = np.argsort(screen.depth, kind="stable").astype(np.int64)
    offsets, ids = bin_gaussians(xy, radius, order, camera.width, camera.height, TILE)
    conic = screen.conic.astype(np.float64)
    opacity = screen.opacity.astype(np.float64)
    weights = composite_votes(
        offsets, ids, xy.astype(np.float64), conic, radius.astype(np.float64), opacity, camera.width, camera.height,
        TILE, masks, np.ones((len(opacity), len(masks)), dtype=np.bool_), np.arange(1, len(masks) + 1), 0, 1 + len(masks),
    )  # fmt: skip
    out[screen.index] = np.clip(weights / np.maximum(footprint(opacity, conic), 1e-12)[:, None], 0.0, 1.0)
    return out


def footprint(opacity: np.ndarray, conic: np.ndarray) -> np.ndarray:
    """``(N,)``: each screen Gaussian's whole weight on an unobstructed image, the integral of its alpha
    (opacity x 2 pi / sqrt(det conic)): what a view's weights are divided by to give the share it shows."""
    det = conic[:, 0] * conic[:, 2] - conic[:, 1] ** 2
    return np.minimum(opacity, MAX_ALPHA) * 2.0 * np.pi / np.sqrt(np.maximum(det, 1e-12))


def shown_share(splats: Splats, camera: Camera) -> np.ndarray:
    """``(N,)``: the share of each Gaussian this camera's image shows (0 for those behind it or off screen)."""
    return footprint_votes(splats, camera)[:, 0]


def most_shown_share(splats: Splats, cameras: Sequence[Camera]) -> np.ndarray:
    """``(N,)``: the largest share of each Gaussian that any of ``cameras`` shows."""
    best = np.zeros(len(splats.means), dtype=np.float64)
    for camera in cameras:
        np.maximum(best, shown_share(splats, camera), out=best)
    return best


# round the head at eye level and from above-behind, and from the top: every side of the hair seen once
AROUND = tuple((float(yaw), float(pitch)) for pitch in (0, 35) for yaw in range(0, 360, 45)) + ((0.0, 80.0),)
# the face from the front, both three-quarters and both sides, at eye level and from a little below
FACE = tuple((float(yaw), float(pitch)) for pitch in (0, -20) for yaw in (-60, -30, 0, 30, 60))
FACE_SIZE, FACE_DISTANCE = 512, 1.6  # pixels, head sizes: a LAM brow is ~10 px tall


@dataclass(frozen=True)
class AvatarViews:
    """The neutral avatar's splats and a set of cameras framed on its head: what the renders of it show."""

    splats: Splats
    cameras: tuple[Camera, ...]

    @classmethod
    def of(
        cls,
        table: pd.DataFrame,
        rig: Rig | None,
        views: Sequence[tuple[float, float]] = AROUND,
        size: int = 320,
        distance: float = 2.6,
    ) -> AvatarViews:
        """``views`` (yaw, pitch in degrees) at ``distance`` head sizes, ``size`` pixels square."""
        world = globalize(table, rig, 0 if rig is None else rig.neutral_timestep)
        frame = head_frame(rig, world)
        cameras = tuple(framed_camera(frame, yaw, pitch, distance, size=size) for yaw, pitch in views)
        return cls(splats_from_table(world), cameras)

    def most_shown_share(self) -> np.ndarray:
        """``(N,)``: the largest share of each Gaussian that one of the views shows."""
        return most_shown_share(self.splats, self.cameras)

    def coverage_votes(self, members: np.ndarray, coverage: float) -> np.ndarray:
        """``(N, 2)``, summed over the views: the share of each Gaussian shown outside / inside the pixels where the
        ``members`` (a boolean mask), rendered alone, cover at least ``coverage`` (alpha). What a person circling the
        part on the renders would take: whatever shows within it, hidden or light as it may be on its own. A
        ``(P, N)`` stack of masks gives ``(P, N, 2)`` from one composite per view (where two parts' pixels overlap,
        the later part's)."""
        stack = np.atleast_2d(np.asarray(members, dtype=bool))
        alone = [self.splats.subset(np.flatnonzero(m)) for m in stack]
        votes = np.zeros((len(stack), len(self.splats.means), 2), dtype=np.float64)
        for camera in self.cameras:  # alpha only: the background colour does not matter
            drawn = np.stack([render(part, camera, backend="cpu").alpha >= coverage for part in alone])
            shares = footprint_votes(self.splats, camera, drawn)
            total = shares.sum(axis=1)
            votes[:, :, 1] += shares[:, 1:].T
            votes[:, :, 0] += total[None, :] - shares[:, 1:].T
        return votes[0] if np.asarray(members).ndim == 1 else votes


def face_views(table: pd.DataFrame, rig: Rig | None) -> AvatarViews:
    """The neutral avatar seen from :data:`FACE`, close enough that a brow is several pixels tall."""
    return AvatarViews.of(table, rig, FACE, FACE_SIZE, FACE_DISTANCE)


def avatar_shown_share(
    table: pd.DataFrame,
    rig: Rig | None,
    views: Sequence[tuple[float, float]] = AROUND,
    size: int = 320,
    distance: float = 2.6,
) -> np.ndarray:
    """``(N,)``: the largest share of each Gaussian of the neutral avatar that a view round the head shows."""
    return AvatarViews.of(table, rig, views, size, distance).most_shown_share()
