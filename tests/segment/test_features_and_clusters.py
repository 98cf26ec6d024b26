"""Feature construction, eps selection and DBSCAN refinement on real numbers."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.segment.cluster import NOISE, cluster_channels, knee_eps
from faceparts_pipeline.segment.features import FEATURE_DIM, SH_CLIP, gaussian_features, normalized_positions
from faceparts_pipeline.segment.losses import sparsity_loss, usage_loss
from faceparts_pipeline.segment.scores import best_iou, segmentation_scores
from tests.conftest import random_table


def test_features_follow_design_section_3():
    table = random_table(100, 3, None, seed=2)
    table[gt.ROTATION] = table[gt.ROTATION].to_numpy() * 3.0  # unnormalised on purpose
    table["f_dc_0"] = np.float32(5.0)  # beyond the clip
    f = gaussian_features(table)
    assert f.shape == (100, FEATURE_DIM) and f.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(f[:, 0:4], axis=1), 1.0, atol=1e-6)
    assert (f[:, 0] >= 0).all()  # sign fixed so w >= 0
    scale = np.exp(table[gt.SCALE].to_numpy(np.float64))
    np.testing.assert_allclose(f[:, 4:7], scale / np.linalg.norm(scale, axis=1, keepdims=True), rtol=1e-5)
    np.testing.assert_allclose(f[:, 7], 1 / (1 + np.exp(-table["opacity"].to_numpy(np.float64))), rtol=1e-5)
    assert (f[:, 8] == SH_CLIP).all()
    np.testing.assert_allclose(f[:, 11:56], np.clip(table[gt.rest_columns(3)].to_numpy(), -SH_CLIP, SH_CLIP), rtol=1e-6)


def test_lower_sh_degree_is_zero_padded_per_channel():
    table = random_table(10, 1, None)
    f = gaussian_features(table)
    rest = f[:, 11:].reshape(10, 3, 15)
    np.testing.assert_allclose(rest[:, 0, :3], np.clip(table[["f_rest_0", "f_rest_1", "f_rest_2"]], -SH_CLIP, SH_CLIP), rtol=1e-6)
    assert (rest[:, :, 3:] == 0).all()


def test_positions_are_mapped_into_the_unit_cube():
    table = random_table(100, 0, None)
    u = normalized_positions(table)
    assert u.min() > 0 and u.max() < 1
    np.testing.assert_allclose(u.min(axis=0), 1e-4, atol=1e-6)


def _blobs(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    a = rng.normal(0, 0.002, (400, 3))
    b = rng.normal(0, 0.002, (400, 3)) + [0.05, 0, 0]
    noise = rng.uniform(-0.1, 0.1, (40, 3))
    return np.concatenate([a, b, noise]), np.array([0] * 400 + [1] * 400 + [2] * 40)


def test_knee_eps_lies_between_blob_spacing_and_noise_spacing():
    rng = np.random.default_rng(0)
    points, _ = _blobs(rng)
    eps = knee_eps(points, min_samples=10)
    inner = np.sort(np.linalg.norm(points[:400, None] - points[None, :400], axis=2), axis=1)[:, 10]
    assert np.median(inner) < eps < 0.02


def test_dbscan_separates_blobs_and_drops_noise():
    rng = np.random.default_rng(1)
    points, truth = _blobs(rng)
    channels = np.zeros(len(points), dtype=np.int32)
    result = cluster_channels(points, channels, "auto", 10, method="dbscan", noise="drop")  # the paper's refinement
    a, b = (np.bincount(result.cluster[s][result.cluster[s] >= 0]).argmax() for s in (slice(0, 400), slice(400, 800)))
    assert a != b
    assert (result.cluster[:400] == a).mean() > 0.95 and (result.cluster[400:800] == b).mean() > 0.95  # blob tails may be noise
    assert (result.cluster[800:] == NOISE).mean() > 0.9  # scattered points are noise
    assert set(result.eps) == {0}
    fixed = cluster_channels(points, channels, 0.004, 10, method="dbscan", noise="drop")
    assert ((fixed.cluster[:800] == fixed.cluster[0]) == (truth[:800] == 0)).mean() > 0.99


def test_cluster_parameters_are_validated():
    points = np.zeros((20, 3))
    with pytest.raises(ValueError, match="eps"):
        cluster_channels(points, np.zeros(20, int), -1.0, 5)
    with pytest.raises(ValueError, match="min_samples"):
        cluster_channels(points, np.zeros(20, int), 0.1, 0)


def test_scores_on_a_known_partition():
    truth = np.array(["a"] * 4 + ["b"] * 4)
    channels = np.zeros(8, dtype=np.int32)
    clusters = np.array([0, 0, 0, 0, 1, 1, 1, NOISE])
    scores = segmentation_scores(channels, clusters, truth)
    assert scores["best_iou"] == {"a": 1.0, "b": 0.75}
    assert scores["ari_channels"] == 0.0
    assert best_iou(np.full(8, -1), truth) == {"a": 0.0, "b": 0.0}


def test_bottleneck_losses():
    one_hot = torch.eye(3)
    assert float(sparsity_loss(one_hot)) == pytest.approx(0.0, abs=1e-6)
    assert float(usage_loss(one_hot)) == pytest.approx(0.0, abs=1e-6)  # every channel used equally
    collapsed = torch.tensor([[1.0, 0, 0]] * 3)
    assert float(usage_loss(collapsed)) == pytest.approx(np.log(3), rel=1e-4)
    assert float(sparsity_loss(torch.full((2, 3), 1 / 3))) == pytest.approx(np.log(3), rel=1e-4)
