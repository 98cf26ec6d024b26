"""Other 3DGS file formats, read into the same Gaussian table: antimatter15 ``.splat`` and
SuperSplat / PlayCanvas compressed ``.ply``. Both are plain (global, unbound) 3DGS.

No maintained Python package reads either format, so the decoders are written here from the
formats' definitions (antimatter15/splat's converter, PlayCanvas splat-transform's decompressor).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError

SH_C0 = 0.28209479177387814
SPLAT_RECORD = 32  # position 3 x f32, scale 3 x f32 (linear), RGBA 4 x u8, rotation 4 x u8 (w x y z)
CHUNK_SIZE = 256  # compressed PLY: splats per quantisation chunk
CHUNK_BOUNDS = ["min_x", "min_y", "min_z", "max_x", "max_y", "max_z"]
CHUNK_SCALES = ["min_scale_x", "min_scale_y", "min_scale_z", "max_scale_x", "max_scale_y", "max_scale_z"]
CHUNK_COLOURS = ["min_r", "min_g", "min_b", "max_r", "max_g", "max_b"]
PACKED = ["packed_position", "packed_rotation", "packed_scale", "packed_color"]
_EPS = 1e-6


def _logit(alpha: np.ndarray) -> np.ndarray:
    alpha = np.clip(alpha, _EPS, 1 - _EPS)
    return np.log(alpha / (1 - alpha))


def _table(columns: dict[str, np.ndarray], data: bytes, source: str, avatar_id: str | None, degree: int) -> pd.DataFrame:
    for name in gt.float_columns(degree):
        columns.setdefault(name, np.zeros(len(columns[gt.POSITION[0]]), dtype=np.float32))
        values = columns[name] = np.asarray(columns[name], dtype=np.float32)
        if not np.isfinite(values).all():
            raise AvatarInputError(source, name, "expected finite values after decoding")
    return gt.table_from_file(columns, data, source, avatar_id, degree)


def read_splat(data: bytes, source: str | Path, avatar_id: str | None = None) -> pd.DataFrame:
    """antimatter15 ``.splat``: 32-byte records, no header; colour is SH degree 0."""
    source = str(source)
    if not data or len(data) % SPLAT_RECORD:
        raise AvatarInputError(source, "records", f"expected a non-empty multiple of {SPLAT_RECORD} bytes, found {len(data)}")
    records = np.frombuffer(data, dtype=[("xyz", "<f4", 3), ("scale", "<f4", 3), ("rgba", "u1", 4), ("rot", "u1", 4)])
    scale = records["scale"].astype(np.float64)
    if not (np.isfinite(scale).all() and (scale > 0).all()):
        raise AvatarInputError(source, "scale", "expected positive finite (linear) scales")
    rot = (records["rot"].astype(np.float64) - 128.0) / 128.0
    norm = np.linalg.norm(rot, axis=1, keepdims=True)
    rot = np.where(norm > 0, rot / np.maximum(norm, 1e-12), [1.0, 0.0, 0.0, 0.0])
    rgba = records["rgba"].astype(np.float64) / 255.0
    columns = {name: records["xyz"][:, i] for i, name in enumerate(gt.POSITION)}
    columns.update({name: np.log(scale[:, i]) for i, name in enumerate(gt.SCALE)})
    columns.update({name: (rgba[:, i] - 0.5) / SH_C0 for i, name in enumerate(gt.F_DC)})
    columns[gt.OPACITY] = _logit(rgba[:, 3])
    columns.update({name: rot[:, i] for i, name in enumerate(gt.ROTATION)})
    return _table(columns, data, source, avatar_id, 0)


def is_compressed_ply(ply) -> bool:
    """A PlayCanvas compressed PLY: a ``chunk`` element and packed uint32 vertex properties."""
    names = {e.name for e in ply.elements}
    return "chunk" in names and "vertex" in names and set(PACKED) <= set(ply["vertex"].data.dtype.names or ())


def _unorm(values: np.ndarray, shift: int, bits: int) -> np.ndarray:
    mask = (1 << bits) - 1
    return ((values >> np.uint32(shift)) & np.uint32(mask)).astype(np.float64) / mask


def _unpack_111011(values: np.ndarray) -> np.ndarray:
    return np.stack([_unorm(values, 21, 11), _unorm(values, 11, 10), _unorm(values, 0, 11)], axis=1)


def _unpack_rotation(values: np.ndarray) -> np.ndarray:
    """Smallest-three encoding: 2 bits name the largest component, 10 bits each for the others."""
    norm = np.sqrt(2.0)  # the other three lie in [-1/sqrt2, 1/sqrt2]
    abc = np.stack([(_unorm(values, s, 10) - 0.5) * norm for s in (20, 10, 0)], axis=1)
    largest = np.sqrt(np.maximum(0.0, 1.0 - (abc**2).sum(axis=1)))
    which = (values >> np.uint32(30)).astype(np.int64)
    out = np.empty((len(values), 4))
    for k in range(4):
        rows = which == k
        others = [i for i in range(4) if i != k]
        out[np.ix_(rows, others)] = abc[rows]
        out[rows, k] = largest[rows]
    return out


def read_compressed_ply(ply, data: bytes, source: str | Path, avatar_id: str | None = None) -> pd.DataFrame:
    """SuperSplat's compressed PLY (positions, scales, colours quantised per 256-splat chunk)."""
    source = str(source)
    chunk, vertex = ply["chunk"].data, ply["vertex"].data
    for name in CHUNK_BOUNDS + CHUNK_SCALES:
        if name not in (chunk.dtype.names or ()):
            raise AvatarInputError(source, name, "missing chunk property of a compressed PLY")
    for name in PACKED:
        if vertex.dtype[name] != np.dtype("uint32"):
            raise AvatarInputError(source, name, f"expected uint32, found {vertex.dtype[name]}")
    n = len(vertex)
    if len(chunk) != -(-n // CHUNK_SIZE):
        raise AvatarInputError(source, "chunk", f"expected {-(-n // CHUNK_SIZE)} chunks for {n} splats, found {len(chunk)}")
    ci = np.arange(n) // CHUNK_SIZE

    def lerp(lo: str, hi: str, t: np.ndarray) -> np.ndarray:
        return chunk[lo][ci].astype(np.float64) * (1 - t) + chunk[hi][ci].astype(np.float64) * t

    pos, scale = _unpack_111011(vertex["packed_position"]), _unpack_111011(vertex["packed_scale"])
    colour = np.stack([_unorm(vertex["packed_color"], s, 8) for s in (24, 16, 8, 0)], axis=1)
    has_colours = set(CHUNK_COLOURS) <= set(chunk.dtype.names)
    columns = {}
    for i, axis in enumerate("xyz"):
        columns[gt.POSITION[i]] = lerp(f"min_{axis}", f"max_{axis}", pos[:, i])
        columns[gt.SCALE[i]] = lerp(f"min_scale_{axis}", f"max_scale_{axis}", scale[:, i])
    for i, c in enumerate("rgb"):
        value = lerp(f"min_{c}", f"max_{c}", colour[:, i]) if has_colours else colour[:, i]
        columns[gt.F_DC[i]] = (value - 0.5) / SH_C0
    columns[gt.OPACITY] = _logit(colour[:, 3])
    rot = _unpack_rotation(vertex["packed_rotation"])
    columns.update({name: rot[:, i] for i, name in enumerate(gt.ROTATION)})
    degree = 0
    if "sh" in {e.name for e in ply.elements}:
        sh = ply["sh"].data
        rest = [name for name in sh.dtype.names if name.startswith("f_rest_")]
        degree = gt.sh_degree_from_rest(len(rest), source)
        if len(sh) != n:
            raise AvatarInputError(source, "sh", f"expected {n} rows, one per splat, found {len(sh)}")
        for name in rest:
            q = sh[name].astype(np.float64)
            unit = np.where(q == 0, 0.0, np.where(q == 255, 1.0, (q + 0.5) / 256))
            columns[name] = (unit - 0.5) * 8
    return _table(columns, data, source, avatar_id, degree)
