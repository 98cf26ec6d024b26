"""Tile-based front-to-back alpha compositing on the CPU, in numba.

Hand-written because no installable library rasterises Gaussians on a CPU (gsplat's rasteriser
needs CUDA; see shared/research/performance.md), and a vectorised torch version is ~50x slower.
Each 16x16 tile gets a depth-sorted list of the Gaussians whose 3-sigma box touches it (a counting
sort over tiles of the globally depth-sorted Gaussians); tiles composite in parallel with
per-pixel early termination, as in 3DGS.
"""

from __future__ import annotations

import numba
import numpy as np

TILE = 16
MIN_ALPHA = 1.0 / 255.0
MAX_ALPHA = 0.99
MIN_TRANSMITTANCE = 1e-4


@numba.njit(cache=True)
def _tile_rects(xy, radius, width, height, tile):
    n = xy.shape[0]
    tiles_x = (width + tile - 1) // tile
    tiles_y = (height + tile - 1) // tile
    rect = np.empty((n, 4), dtype=np.int64)
    for i in range(n):
        rect[i, 0] = min(max(int((xy[i, 0] - radius[i]) // tile), 0), tiles_x)
        rect[i, 1] = min(max(int((xy[i, 0] + radius[i]) // tile) + 1, 0), tiles_x)
        rect[i, 2] = min(max(int((xy[i, 1] - radius[i]) // tile), 0), tiles_y)
        rect[i, 3] = min(max(int((xy[i, 1] + radius[i]) // tile) + 1, 0), tiles_y)
    return rect


@numba.njit(cache=True)
def bin_gaussians(xy, radius, order, width, height, tile):
    """Per-tile lists of Gaussian ids in ``order`` (front to back): ``(offsets, ids)``."""
    tiles_x = (width + tile - 1) // tile
    tiles_y = (height + tile - 1) // tile
    rect = _tile_rects(xy, radius, width, height, tile)
    counts = np.zeros(tiles_x * tiles_y + 1, dtype=np.int64)
    for i in range(xy.shape[0]):
        for ty in range(rect[i, 2], rect[i, 3]):
            for tx in range(rect[i, 0], rect[i, 1]):
                counts[ty * tiles_x + tx + 1] += 1
    offsets = np.cumsum(counts)
    ids = np.empty(offsets[-1], dtype=np.int32)
    fill = offsets[:-1].copy()
    for k in range(order.shape[0]):
        i = order[k]
        for ty in range(rect[i, 2], rect[i, 3]):
            for tx in range(rect[i, 0], rect[i, 1]):
                t = ty * tiles_x + tx
                ids[fill[t]] = i
                fill[t] += 1
    return offsets, ids


@numba.njit(parallel=True, cache=True, fastmath=True)
def composite(offsets, ids, xy, conic, radius, rgb, opacity, width, height, tile, background):
    """Front-to-back compositing of every tile; returns ``(rgb (H, W, 3), alpha (H, W))``."""
    tiles_x = (width + tile - 1) // tile
    tiles_y = (height + tile - 1) // tile
    out = np.empty((height, width, 3), dtype=np.float32)
    alpha_out = np.empty((height, width), dtype=np.float32)
    for t in numba.prange(tiles_x * tiles_y):
        _composite_tile(t, offsets, ids, xy, conic, radius, rgb, opacity, width, tile, background, out, alpha_out)
    return out, alpha_out


@numba.njit(parallel=True, cache=True, fastmath=True)
def composite_tiles(offsets, ids, xy, conic, radius, rgb, opacity, width, tile, background, tiles, out, alpha_out):
    """:func:`composite` of the listed tiles only, written into ``out`` / ``alpha_out`` (the rest left as they are)."""
    for k in numba.prange(tiles.shape[0]):
        _composite_tile(tiles[k], offsets, ids, xy, conic, radius, rgb, opacity, width, tile, background, out, alpha_out)


@numba.njit(cache=True, fastmath=True)
def _composite_tile(t, offsets, ids, xy, conic, radius, rgb, opacity, width, tile, background, out, alpha_out):
    height = out.shape[0]
    tiles_x = (width + tile - 1) // tile
    x0 = (t % tiles_x) * tile
    y0 = (t // tiles_x) * tile
    x1 = min(x0 + tile, width)
    y1 = min(y0 + tile, height)
    acc = np.zeros((tile, tile, 3), dtype=np.float32)
    trans = np.ones((tile, tile), dtype=np.float32)
    live = (x1 - x0) * (y1 - y0)
    for k in range(offsets[t], offsets[t + 1]):
        if live == 0:
            break
        g = ids[k]
        gx, gy, r = xy[g, 0], xy[g, 1], radius[g]
        a, b, c = conic[g, 0], conic[g, 1], conic[g, 2]
        op = opacity[g]
        # below this exponent op * exp(power) < MIN_ALPHA: skip the exp (most of a 3-sigma box lies
        # there; 2x faster, the same pixels). A hair lower than the exact bound, so rounding never skips a pixel.
        cut = np.log(MIN_ALPHA / op) - 1e-4 if op >= MIN_ALPHA else 1.0
        px0 = max(x0, int(gx - r))
        px1 = min(x1, int(gx + r) + 1)
        py0 = max(y0, int(gy - r))
        py1 = min(y1, int(gy + r) + 1)
        for py in range(py0, py1):
            dy = py + 0.5 - gy
            for px in range(px0, px1):
                ly, lx = py - y0, px - x0
                tr = trans[ly, lx]
                if tr < MIN_TRANSMITTANCE:
                    continue
                dx = px + 0.5 - gx
                power = -0.5 * (a * dx * dx + c * dy * dy) - b * dx * dy
                if power > 0.0 or power < cut:
                    continue
                alpha = min(MAX_ALPHA, op * np.exp(power))
                if alpha < MIN_ALPHA:
                    continue
                weight = alpha * tr
                acc[ly, lx, 0] += weight * rgb[g, 0]
                acc[ly, lx, 1] += weight * rgb[g, 1]
                acc[ly, lx, 2] += weight * rgb[g, 2]
                tr *= 1.0 - alpha
                trans[ly, lx] = tr
                if tr < MIN_TRANSMITTANCE:
                    live -= 1
    for py in range(y0, y1):
        for px in range(x0, x1):
            tr = trans[py - y0, px - x0]
            for ch in range(3):
                out[py, px, ch] = acc[py - y0, px - x0, ch] + tr * background[ch]
            alpha_out[py, px] = 1.0 - tr


@numba.njit(cache=True)
def tiles_touched(xy, radius, width, height, tile):
    """Whether each tile (row-major) lies under the 3-sigma box of any of these Gaussians."""
    tiles_x = (width + tile - 1) // tile
    tiles_y = (height + tile - 1) // tile
    rect = _tile_rects(xy, radius, width, height, tile)
    touched = np.zeros(tiles_x * tiles_y, dtype=np.bool_)
    for i in range(xy.shape[0]):
        for ty in range(rect[i, 2], rect[i, 3]):
            for tx in range(rect[i, 0], rect[i, 1]):
                touched[ty * tiles_x + tx] = True
    return touched


@numba.njit(cache=True)
def touching(xy, radius, touched, width, height, tile):
    """Which Gaussians' 3-sigma boxes reach a ``touched`` tile."""
    tiles_x = (width + tile - 1) // tile
    rect = _tile_rects(xy, radius, width, height, tile)
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    for i in range(xy.shape[0]):
        for ty in range(rect[i, 2], rect[i, 3]):
            for tx in range(rect[i, 0], rect[i, 1]):
                if touched[ty * tiles_x + tx]:
                    out[i] = True
    return out
