"""The disentangler's inputs and targets (docs/architecture.md, "The method"; the paper's "Experiments").

Inputs: global centres mapped to [0, 1]^3 by the avatar's bounding box. Targets (56 values): unit
quaternion with w >= 0 (4), scale normalised per point (3), sigmoid opacity (1) and the 48 SH
coefficients (DC then rest, channel-major) clipped to [-2.4, 2.4]; lower SH degrees are zero-padded.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt

INPUT_COLUMNS = ["u", "v", "w"]  # the normalised centres the network reads
FEATURE_DIM = 56
SH_CLIP = 2.4
FEATURE_NAMES = (
    [f"rot_{i}" for i in range(4)]
    + [f"scale_{i}" for i in range(3)]
    + ["opacity"]
    + [f"f_dc_{i}" for i in range(3)]
    + [f"f_rest_{i}" for i in range(45)]
)


def normalized_positions(table: pd.DataFrame, margin: float = 1e-4) -> np.ndarray:
    """Global centres mapped into ``[0, 1)^3`` by their bounding box (a hair of margin keeps 1.0 out)."""
    xyz = table[gt.POSITION].to_numpy(dtype=np.float64)
    lo, hi = xyz.min(axis=0), xyz.max(axis=0)
    span = np.where(hi - lo > 0, hi - lo, 1.0)
    return ((xyz - lo) / span * (1 - 2 * margin) + margin).astype(np.float32)


def gaussian_features(table: pd.DataFrame) -> np.ndarray:
    """The 56 reconstruction targets of every Gaussian of a *global* table, float32 ``(N, 56)``."""
    n = len(table)
    quat = table[gt.ROTATION].to_numpy(dtype=np.float64)
    quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    quat = quat * np.where(quat[:, :1] < 0, -1.0, 1.0)
    scale = np.exp(table[gt.SCALE].to_numpy(dtype=np.float64))
    scale = scale / np.linalg.norm(scale, axis=1, keepdims=True)
    opacity = gt.opacity_of(table)
    sh = np.zeros((n, 48))
    sh[:, :3] = table[gt.F_DC].to_numpy(dtype=np.float64)
    rest = gt.rest_columns(gt.sh_degree_of(table))
    if rest:
        per_channel = len(rest) // 3
        values = table[rest].to_numpy(dtype=np.float64).reshape(n, 3, per_channel)
        padded = np.zeros((n, 3, 15))
        padded[:, :, :per_channel] = values  # keep each channel's coefficients at their degree-3 slots
        sh[:, 3:] = padded.reshape(n, 45)
    features = np.concatenate([quat, scale, opacity[:, None], np.clip(sh, -SH_CLIP, SH_CLIP)], axis=1)
    return features.astype(np.float32)
