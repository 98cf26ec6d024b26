"""antimatter15 ``.splat`` <-> Gaussian table: plain (global, unbound) 3DGS, SH degree 0, 8-bit colour and rotation.

No maintained Python package reads or writes the format, so both are written here from its definition
(antimatter15/splat's converter): 32-byte records, no header.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats._decoded import decoded_table, logit

log = logging.getLogger(__name__)
SPLATSPLAT_DTYPE = 32  # position 3 x f32, scale 3 x f32 (linear), RGBA 4 x u8, rotation 4 x u8 (w x y z)
SPLAT_DTYPE = np.dtype([("xyz", "<f4", 3), ("scale", "<f4", 3), ("rgba", "u1", 4), ("rot", "u1", 4)])


def read_splat(data: bytes, source: str | Path, avatar_id: str | None = None) -> pd.DataFrame:
    """antimatter15 ``.splat``: 32-byte records, no header; colour is SH degree 0."""
    source = str(source)
    if not data or len(data) % SPLATSPLAT_DTYPE:
        raise AvatarInputError(source, "records", f"expected a non-empty multiple of {SPLATSPLAT_DTYPE} bytes, found {len(data)}")
    records = np.frombuffer(data, dtype=SPLAT_DTYPE)
    scale = records["scale"].astype(np.float64)
    if not (np.isfinite(scale).all() and (scale > 0).all()):
        raise AvatarInputError(source, "scale", "expected positive finite (linear) scales")
    rot = (records["rot"].astype(np.float64) - 128.0) / 128.0
    norm = np.linalg.norm(rot, axis=1, keepdims=True)
    rot = np.where(norm > 0, rot / np.maximum(norm, 1e-12), [1.0, 0.0, 0.0, 0.0])
    rgba = records["rgba"].astype(np.float64) / 255.0
    columns = {name: records["xyz"][:, i] for i, name in enumerate(gt.POSITION)}
    columns.update({name: np.log(scale[:, i]) for i, name in enumerate(gt.SCALE)})
    columns.update({name: gt.dc_from_rgb(rgba[:, i]) for i, name in enumerate(gt.F_DC)})
    columns[gt.OPACITY] = logit(rgba[:, 3])
    columns.update({name: rot[:, i] for i, name in enumerate(gt.ROTATION)})
    return decoded_table(columns, data, source, avatar_id, 0)


def write_splat(table: pd.DataFrame) -> bytes:
    """A global Gaussian table as ``.splat`` bytes, in table order; 8-bit values rounded to nearest, so reading gives them back.

    The format holds world-space Gaussians of SH degree 0: a bound (triangle-local) table is refused, higher
    SH bands are dropped (with a warning), as LAM's writer drops them.
    """
    gt.validate_table(table)
    source = table.attrs.get(gt.ATTR_SOURCE) or None
    if gt.BINDING in table.columns:
        raise AvatarInputError(source, gt.BINDING, "expected a global (unbound) table: .splat holds world-space Gaussians")
    degree = gt.sh_degree_of(table)
    if degree:
        log.warning("%s: .splat stores SH degree 0 only; the degree-%d view-dependent colour is dropped", source, degree)
    out = np.zeros(len(table), dtype=SPLAT_DTYPE)
    out["xyz"] = table[gt.POSITION].to_numpy(np.float32)
    scale = np.exp(table[gt.SCALE].to_numpy(np.float64)).astype(np.float32)
    if not (np.isfinite(scale).all() and (scale > 0).all()):
        raise AvatarInputError(source, "scale_0..scale_2", "expected log scales whose exp is a positive finite float32")
    out["scale"] = scale
    rgb = gt.rgb_from_dc(table[gt.F_DC].to_numpy(np.float64))
    alpha = gt.opacity_of(table)
    out["rgba"] = _byte(np.column_stack([rgb, alpha]) * 255.0)
    rot = table[gt.ROTATION].to_numpy(np.float64)
    norm = np.linalg.norm(rot, axis=1, keepdims=True)
    if (norm == 0).any():
        raise AvatarInputError(
            source, "rot_0..rot_3", f"expected non-zero quaternions, found {int((norm == 0).sum())} of length 0"
        )
    out["rot"] = _byte(rot / norm * 128.0 + 128.0)
    return out.tobytes()


def _byte(values: np.ndarray) -> np.ndarray:
    """Values on the 0..255 scale as the nearest byte."""
    return np.clip(np.rint(values), 0, 255).astype(np.uint8)
