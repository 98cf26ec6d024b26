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

import numba
import numpy as np
import pandas as pd

from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.framing import framed_camera, head_frame
from faceparts_pipeline.render.projection import project_cpu
from faceparts_pipeline.render.rasterize import MAX_ALPHA, MIN_ALPHA, MIN_TRANSMITTANCE, TILE, bin_gaussians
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


def shown_share(splats: Splats, camera: Camera) -> np.ndarray:
    """``(N,)``: the share of each Gaussian this camera's image shows (0 for those behind it or off screen)."""
    screen = project_cpu(splats, camera)
    out = np.zeros(len(splats.means), dtype=np.float64)
    if not len(screen.index):
        return out
    xy, radius = screen.xy.astype(np.float32), screen.radius.astype(np.float32)
    order = np.argsort(screen.depth, kind="stable").astype(np.int64)
    offsets, ids = bin_gaussians(xy, radius, order, camera.width, camera.height, TILE)
    conic = screen.conic.astype(np.float64)
    opacity = screen.opacity.astype(np.float64)
    no_masks = np.zeros((0, camera.height, camera.width), dtype=np.bool_)
    weights = composite_votes(
        offsets, ids, xy.astype(np.float64), conic, radius.astype(np.float64), opacity, camera.width, camera.height,
        TILE, no_masks, np.zeros((len(opacity), 0), dtype=np.bool_), np.zeros(0, dtype=np.int64), 0, 1,
    )[:, 0]  # fmt: skip
    det = conic[:, 0] * conic[:, 2] - conic[:, 1] ** 2
    footprint = np.minimum(opacity, MAX_ALPHA) * 2.0 * np.pi / np.sqrt(np.maximum(det, 1e-12))
    out[screen.index] = np.clip(weights / np.maximum(footprint, 1e-12), 0.0, 1.0)
    return out


def most_shown_share(splats: Splats, cameras: Sequence[Camera]) -> np.ndarray:
    """``(N,)``: the largest share of each Gaussian that any of ``cameras`` shows."""
    best = np.zeros(len(splats.means), dtype=np.float64)
    for camera in cameras:
        np.maximum(best, shown_share(splats, camera), out=best)
    return best


# round the head at eye level and from above-behind, and from the top: every side of the hair seen once
AROUND = tuple((float(yaw), float(pitch)) for pitch in (0, 35) for yaw in range(0, 360, 45)) + ((0.0, 80.0),)


def avatar_shown_share(
    table: pd.DataFrame,
    rig: Rig | None,
    views: Sequence[tuple[float, float]] = AROUND,
    size: int = 320,
    distance: float = 2.6,
) -> np.ndarray:
    """``(N,)``: the largest share of each Gaussian of the neutral avatar that a view round the head shows."""
    timestep = 0 if rig is None else rig.neutral_timestep
    world = globalize(table, rig, timestep)
    frame = head_frame(rig, world)
    cameras = [framed_camera(frame, yaw, pitch, distance, size=size) for yaw, pitch in views]
    return most_shown_share(splats_from_table(world), cameras)
