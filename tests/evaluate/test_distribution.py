"""FID and KID against their textbook definitions on small feature sets."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg

from faceparts_pipeline.evaluate.distribution import frechet_distance, kernel_inception_distance


def _fid_with_sqrtm(a: np.ndarray, b: np.ndarray) -> float:
    s1, s2 = np.cov(a, rowvar=False), np.cov(b, rowvar=False)
    root = linalg.sqrtm(s1 @ s2).real
    return float(np.sum((a.mean(0) - b.mean(0)) ** 2) + np.trace(s1 + s2 - 2 * root))


@pytest.mark.parametrize(("n1", "n2", "d"), [(40, 30, 6), (12, 9, 20)])  # full-rank and rank-deficient covariances
def test_fid_matches_the_sqrtm_formula(n1, n2, d):
    rng = np.random.default_rng(n1 + d)
    a = rng.normal(size=(n1, d))
    b = rng.normal(size=(n2, d)) @ rng.normal(size=(d, d)) * 0.5 + 0.3
    assert frechet_distance(a, b) == pytest.approx(_fid_with_sqrtm(a, b), rel=1e-6, abs=1e-8)


def test_identical_sets_score_zero_and_a_shift_scores_its_square():
    a = np.random.default_rng(0).normal(size=(50, 16))
    assert frechet_distance(a, a) == pytest.approx(0.0, abs=1e-8)
    shift = np.zeros(16)
    shift[3] = 2.0
    assert frechet_distance(a, a + shift) == pytest.approx(4.0, rel=1e-6)


def test_kid_is_near_zero_for_one_distribution_and_grows_with_a_shift():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(200, 8)), rng.normal(size=(200, 8))
    same, shifted = kernel_inception_distance(a, b), kernel_inception_distance(a, b + 1.0)
    assert abs(same) < 0.02 < shifted


def test_bad_feature_sets_are_refused():
    with pytest.raises(ValueError, match="at least 2"):
        frechet_distance(np.zeros((1, 4)), np.zeros((5, 4)))
    with pytest.raises(ValueError, match="one width"):
        kernel_inception_distance(np.zeros((3, 4)), np.zeros((3, 5)))
