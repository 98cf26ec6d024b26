"""Ground-truth scores of a segmentation: adjusted Rand index, best-match IoU per true part, and what a user gets by name.

A swap takes a part by name (``swap --segments beard`` takes every segment named ``beard``), so the score that
counts is the IoU of the union of the segments *named* a part; the best-match IoU says what the segmentation
found, whatever it was named.
"""

from __future__ import annotations

import numpy as np
from sklearn.metrics import adjusted_rand_score

from faceparts_pipeline.segment.hair_parts import HAIR_PARTS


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


def named_iou(names: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """For every true part, the IoU of the union of the Gaussians whose segment is named like it (what a swap takes)."""
    names, truth = np.asarray(names).astype(str), np.asarray(truth).astype(str)
    scores = {}
    for part in np.unique(truth):
        named, true = names == part, truth == part
        scores[str(part)] = float((named & true).sum() / max(int((named | true).sum()), 1))
    return scores


def named_without_truth(names: np.ndarray, truth: np.ndarray, parts: tuple[str, ...] = HAIR_PARTS) -> dict[str, int]:
    """For every hair part, how many Gaussians are named it that the truth gives to something else (a beard named on
    a clean-shaven chin, hair on a bald scalp)."""
    names, truth = np.asarray(names).astype(str), np.asarray(truth).astype(str)
    return {part: int(((names == part) & (truth != part)).sum()) for part in parts}


def segmentation_scores(channels: np.ndarray, clusters: np.ndarray, truth: np.ndarray, names: np.ndarray | None = None) -> dict:
    """``ari_channels``, ``ari_segments`` (noise as its own label) and ``best_iou`` per part; given ``names`` (each
    Gaussian's segment name, '' for dropped noise) also ``named_iou`` per part and ``named_without_truth``."""
    truth = np.asarray(truth).astype(str)
    segments = segment_ids(channels, clusters)
    scores = {
        "ari_channels": float(adjusted_rand_score(truth, channels)),
        "ari_segments": float(adjusted_rand_score(truth, segments)),
        "best_iou": best_iou(segments, truth),
    }
    if names is not None:
        scores["named_iou"] = named_iou(names, truth)
        scores["named_without_truth"] = named_without_truth(names, truth)
    return scores
