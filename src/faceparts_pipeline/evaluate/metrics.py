"""Per-frame distances between an original and an edited render (paper: ID, AED, APD).

The paper's AED/APD come from Deep3DFace coefficients; ours from MediaPipe, so the scales differ:
AED is the mean absolute difference of the 52 blendshape coefficients (each in [0, 1]), APD the mean
absolute difference of yaw, pitch and roll in radians. ID is the cosine similarity of identity
embeddings. A frame where either face is not found yields NaN, counted by the report.
"""

from __future__ import annotations

import numpy as np


def identity_similarity(a: np.ndarray | None, b: np.ndarray | None) -> float:
    """Cosine similarity of two identity embeddings; NaN when either face was not found."""
    if a is None or b is None:
        return float("nan")
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))


def mean_abs_distance(a: np.ndarray | None, b: np.ndarray | None) -> float:
    """Mean absolute difference of two coefficient vectors (AED on blendshapes, APD on angles)."""
    if a is None or b is None:
        return float("nan")
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"expected coefficient vectors of one shape, found {a.shape} and {b.shape}")
    return float(np.abs(a - b).mean())
