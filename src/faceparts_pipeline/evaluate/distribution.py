"""FID and KID between two sets of Inception features.

FID's trace term tr((S1 S2)^1/2) is computed exactly from the centred feature matrices instead of
with ``scipy.linalg.sqrtm`` on 2048 x 2048 covariances: for n images the nonzero eigenvalues of
S1 S2 are the squared singular values of A1 A2^T / sqrt((n1-1)(n2-1)) (an n1 x n2 matrix), so the
term is a sum of singular values. Same number, milliseconds instead of tens of seconds, and no
complex round-off from sqrtm on the rank-deficient covariances small evaluation sets give.
"""

from __future__ import annotations

import numpy as np


def _check(a: np.ndarray, b: np.ndarray, minimum: int) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise ValueError(f"expected two (N, D) feature sets of one width, found {a.shape} and {b.shape}")
    if len(a) < minimum or len(b) < minimum:
        raise ValueError(f"expected at least {minimum} images per set, found {len(a)} and {len(b)}")
    return a, b


def frechet_distance(a: np.ndarray, b: np.ndarray) -> float:
    """FID: |mu1 - mu2|^2 + tr(S1) + tr(S2) - 2 tr((S1 S2)^1/2), covariances unbiased (as pytorch-fid)."""
    a, b = _check(a, b, 2)
    ca, cb = a - a.mean(0), b - b.mean(0)
    na, nb = len(a) - 1, len(b) - 1
    cross = np.linalg.svd(ca @ cb.T, compute_uv=False).sum() / np.sqrt(na * nb)
    mean_term = float(np.sum((a.mean(0) - b.mean(0)) ** 2))
    value = mean_term + (ca**2).sum() / na + (cb**2).sum() / nb - 2.0 * cross
    return max(float(value), 0.0)


def kernel_inception_distance(a: np.ndarray, b: np.ndarray) -> float:
    """KID: unbiased MMD^2 with the cubic polynomial kernel (x.y / d + 1)^3 (Binkowski et al. 2018)."""
    a, b = _check(a, b, 2)
    d = a.shape[1]
    kaa, kbb, kab = ((x @ y.T / d + 1.0) ** 3 for x, y in ((a, a), (b, b), (a, b)))
    m, n = len(a), len(b)
    within_a = (kaa.sum() - np.trace(kaa)) / (m * (m - 1))
    within_b = (kbb.sum() - np.trace(kbb)) / (n * (n - 1))
    return float(within_a + within_b - 2.0 * kab.mean())
