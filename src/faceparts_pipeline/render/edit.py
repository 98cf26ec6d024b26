"""Frames of an edited avatar from its original's frame: only the tiles the edit touches are composited again.

A transfer keeps most of the target's Gaussians as they are (same place, same colour): it removes
some (replacement), dims some (overlap) and appends the segment's. Every 16x16 tile that none of
those reaches has exactly the Gaussians, in exactly the depth order, it had in the original frame,
so its pixels are the original's. :func:`render_edit` projects only the appended Gaussians, reuses
the original's projected, depth-sorted Gaussians for the rest, and composites the touched tiles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.projection import ScreenGaussians, project_cpu
from faceparts_pipeline.render.rasterize import TILE, bin_gaussians, composite_tiles, tiles_touched, touching
from faceparts_pipeline.render.splats import Splats


@dataclass(frozen=True)
class Edit:
    """An edited avatar in terms of its original: its Gaussians where ``keep``, then ``added``.

    ``opacities`` (activated, one per original Gaussian) replaces the kept Gaussians' opacity where
    given (overlap dims them); ``None`` keeps them as they are.
    """

    keep: np.ndarray  # (N,) bool over the original's Gaussians
    added: Splats  # world space, at the frame's timestep
    opacities: np.ndarray | None = None


def render_edit(
    original: ScreenGaussians, original_rgb: np.ndarray, edit: Edit, camera: Camera, background: tuple[float, float, float]
) -> tuple[np.ndarray, float]:
    """The edited frame, in ``original_rgb``'s dtype (float 0..1, or uint8 as :meth:`Image.to_uint8` rounds),
    and the fraction of tiles composited again. ``original`` is the original avatar's projection for ``camera``."""
    keep_rows = edit.keep[original.index]
    changed = ~keep_rows
    kept = original.take(np.flatnonzero(keep_rows))
    if edit.opacities is not None:
        new = edit.opacities[original.index].astype(np.float32)
        changed |= keep_rows & (new != original.opacity)
        kept = ScreenGaussians(kept.index, kept.xy, kept.depth, kept.conic, kept.radius, kept.rgb, new[keep_rows])
    rank = np.cumsum(edit.keep) - 1  # index of a kept Gaussian in the edited avatar
    kept = ScreenGaussians(rank[kept.index], kept.xy, kept.depth, kept.conic, kept.radius, kept.rgb, kept.opacity)
    added = project_cpu(edit.added, camera) if len(edit.added) else None
    w, h = camera.width, camera.height
    dirty = tiles_touched(original.xy[changed], original.radius[changed], w, h, TILE)
    merged = kept
    if added is not None:
        dirty |= tiles_touched(added.xy, added.radius, w, h, TILE)
        merged = ScreenGaussians.concat(kept, added, int(edit.keep.sum()))
    out = original_rgb.copy()
    tiles = np.flatnonzero(dirty)
    if not len(tiles):
        return out, 0.0
    near = merged.take(np.flatnonzero(touching(merged.xy, merged.radius, dirty, w, h, TILE)))
    order = np.argsort(near.depth, kind="stable").astype(np.int64)  # the edited avatar's own order, restricted
    offsets, ids = bin_gaussians(near.xy, near.radius, order, w, h, TILE)
    bg = np.asarray(background, dtype=np.float32)
    rgb = np.empty((h, w, 3), dtype=np.float32)
    alpha = np.empty((h, w), dtype=np.float32)
    composite_tiles(offsets, ids, near.xy, near.conic, near.radius, near.rgb, near.opacity, w, TILE, bg, tiles, rgb, alpha)
    tiles_x = (w + TILE - 1) // TILE
    for t in tiles:
        y0, x0 = (t // tiles_x) * TILE, (t % tiles_x) * TILE
        block = rgb[y0 : y0 + TILE, x0 : x0 + TILE]
        if out.dtype == np.uint8:
            block = (np.clip(block, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
        out[y0 : y0 + TILE, x0 : x0 + TILE] = block
    return out, len(tiles) / dirty.size
