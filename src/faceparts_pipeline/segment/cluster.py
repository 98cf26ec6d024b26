"""Group clustering: DBSCAN (scikit-learn) on global xyz inside each bottleneck channel.

``eps="auto"`` picks each group's radius from its k-distance curve (distance of every point to
its ``min_samples``-th neighbour, sorted): the knee of that curve, found as the point farthest from
the chord between its ends (the "kneedle" rule), separates dense parts from sparse noise.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from sklearn.cluster import DBSCAN
from sklearn.neighbors import NearestNeighbors

log = logging.getLogger(__name__)
NOISE = -1


@dataclass(frozen=True)
class ClusterResult:
    """Cluster id per Gaussian (``-1`` noise, ids restart in each channel) and the eps used per channel."""

    cluster: np.ndarray  # (N,) int32
    eps: dict[int, float]


def knee_eps(points: np.ndarray, min_samples: int, max_points: int = 20000, seed: int = 0) -> float:
    """eps at the knee of the k-distance curve (k = ``min_samples``)."""
    if len(points) <= min_samples:
        raise ValueError(f"k-distance needs more than min_samples={min_samples} points, found {len(points)}")
    sample = points
    if len(points) > max_points:  # the curve's shape is stable under subsampling; keeps it fast
        sample = points[np.random.default_rng(seed).choice(len(points), max_points, replace=False)]
    nn = NearestNeighbors(n_neighbors=min_samples).fit(points)
    distances = np.sort(nn.kneighbors(sample)[0][:, -1])
    x = np.linspace(0.0, 1.0, len(distances))
    span = distances[-1] - distances[0]
    if span <= 0:
        return float(distances[-1]) or 1e-6
    y = (distances - distances[0]) / span
    knee = int(np.argmax(x - y))  # farthest below the chord of the convex, rising curve
    return float(distances[knee])


def cluster_channels(
    xyz: np.ndarray, channels: np.ndarray, eps: float | str, min_samples: int, eps_scale: float = 1.0
) -> ClusterResult:
    """DBSCAN inside every channel; channels smaller than ``min_samples`` are all noise."""
    if not (eps == "auto" or (isinstance(eps, (int, float)) and eps > 0)):
        raise ValueError(f"segment parameter 'eps': expected a positive number or 'auto', found {eps!r}")
    if min_samples < 1:
        raise ValueError(f"segment parameter 'min_samples': expected a positive integer, found {min_samples}")
    cluster = np.full(len(xyz), NOISE, dtype=np.int32)
    used: dict[int, float] = {}
    for channel in np.unique(channels):
        members = np.flatnonzero(channels == channel)
        if len(members) <= min_samples:
            continue
        radius = knee_eps(xyz[members], min_samples) * eps_scale if eps == "auto" else float(eps)
        used[int(channel)] = radius
        labels = DBSCAN(eps=radius, min_samples=min_samples).fit_predict(xyz[members])
        cluster[members] = labels
        log.info(
            "channel %d: %d Gaussians, eps %.5f%s -> %d clusters, %.1f%% noise",
            channel,
            len(members),
            radius,
            " (auto)" if eps == "auto" else "",
            labels.max() + 1,
            100 * np.mean(labels == NOISE),
        )
    return ClusterResult(cluster, used)
