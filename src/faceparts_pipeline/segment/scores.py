"""Ground-truth scores of a segmentation: adjusted Rand index and best-match IoU per true part."""

from __future__ import annotations

import numpy as np
from sklearn.metrics import adjusted_rand_score


def segment_ids(channels: np.ndarray, clusters: np.ndarray) -> np.ndarray:
    """One integer per (channel, cluster); noise (cluster -1) is -1."""
    ids = channels.astype(np.int64) * 100_000 + clusters
    return np.where(clusters < 0, -1, ids)


def best_iou(segments: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """For every true part, the IoU of the segment that overlaps it best (noise is no segment)."""
    scores = {}
    valid = segments >= 0
    seg_sizes = dict(zip(*np.unique(segments[valid], return_counts=True), strict=True))
    for part in np.unique(truth):
        in_part = truth == part
        overlap = segments[in_part & valid]
        if not len(overlap):
            scores[str(part)] = 0.0
            continue
        ids, inter = np.unique(overlap, return_counts=True)
        union = in_part.sum() + np.array([seg_sizes[i] for i in ids]) - inter
        scores[str(part)] = float((inter / union).max())
    return scores


def segmentation_scores(channels: np.ndarray, clusters: np.ndarray, truth: np.ndarray) -> dict:
    """``ari_channels``, ``ari_segments`` (noise as its own label) and ``best_iou`` per part."""
    truth = np.asarray(truth).astype(str)
    segments = segment_ids(channels, clusters)
    return {
        "ari_channels": float(adjusted_rand_score(truth, channels)),
        "ari_segments": float(adjusted_rand_score(truth, segments)),
        "best_iou": best_iou(segments, truth),
    }
