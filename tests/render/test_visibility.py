"""The share of each Gaussian a render shows: whole when alone, the rest of what a front Gaussian lets through."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.render.visibility import AvatarViews, footprint_votes, most_shown_share, shown_share
from tests.render.test_renderer import SIZE, _camera, _splats


def test_a_lone_gaussian_is_shown_whole_and_one_behind_an_opaque_one_hardly_at_all():
    alone = _splats([[0, 0, 1.0]], [[0.004] * 3], [0.6], [[1.0, 0, 0]])
    assert shown_share(alone, _camera())[0] == pytest.approx(1.0, abs=0.03)
    # the same Gaussian 10 cm behind a wide, nearly opaque one: what is left of it is what 1 - 0.99 lets through
    pair = _splats([[0, 0, 0.5], [0, 0, 0.6]], [[0.05, 0.05, 0.001], [0.004] * 3], [0.999, 0.6], [[0, 1.0, 0], [1.0, 0, 0]])
    share = shown_share(pair, _camera())
    assert share[0] > 0.3 and share[1] < 0.02


def test_behind_a_half_transparent_gaussian_a_gaussian_shows_what_it_lets_through():
    front_opacity = 0.5
    pair = _splats(
        [[0, 0, 0.5], [0, 0, 0.6]], [[0.05, 0.05, 0.001], [0.004] * 3], [front_opacity, 0.6], [[0, 1.0, 0], [1.0, 0, 0]]
    )
    # the front one is wide and flat: about its own opacity covers the small one's whole footprint
    assert shown_share(pair, _camera())[1] == pytest.approx(1 - front_opacity, abs=0.06)


def test_off_screen_and_behind_the_camera_are_not_shown_and_another_view_can_show_them():
    splats = _splats([[0, 0, -1.0], [5.0, 0, 1.0]], [[0.004] * 3] * 2, [0.6, 0.6], [[1.0, 0, 0]] * 2)
    assert np.all(shown_share(splats, _camera()) == 0.0)
    turned = np.diag([-1.0, 1.0, -1.0, 1.0])  # the camera turned round: looks down -z
    both = most_shown_share(splats, [_camera(), _camera(turned)])
    assert both[0] == pytest.approx(1.0, abs=0.03) and both[1] == 0.0


def test_footprint_votes_split_what_a_view_shows_between_outside_and_inside_a_mask():
    splats = _splats([[-0.05, 0, 1.0], [0.05, 0, 1.0]], [[0.004] * 3] * 2, [0.6, 0.6], [[1.0, 0, 0]] * 2)
    left = np.zeros((1, SIZE, SIZE), dtype=bool)
    left[0, :, : SIZE // 2] = True  # x < 0 projects left of the optical axis
    votes = footprint_votes(splats, _camera(), left)
    assert votes[0, 1] == pytest.approx(1.0, abs=0.03) and votes[0, 0] == pytest.approx(0.0, abs=1e-6)
    assert votes[1, 0] == pytest.approx(1.0, abs=0.03) and votes[1, 1] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(votes.sum(axis=1), shown_share(splats, _camera()), atol=1e-9)


def test_coverage_votes_take_what_shows_through_and_on_a_part_and_leave_what_shows_beside_it():
    # a wide opaque "brow"; an inner Gaussian behind it that shows only through it; a small light one on it; and
    # "shading" overlapping its edge but drawn mostly beside it
    splats = _splats(
        [[0, 0, 1.0], [0, 0, 1.02], [0.005, 0, 0.99], [0.04, 0, 1.0]],
        [[0.02, 0.005, 0.0005], [0.004, 0.002, 0.0005], [0.002, 0.002, 0.0005], [0.01, 0.005, 0.0005]],
        [0.8, 0.9, 0.5, 0.5],
        [[0.1, 0.1, 0.1], [0.1, 0.1, 0.1], [0.9, 0.9, 0.9], [0.4, 0.4, 0.4]],
    )
    views = AvatarViews(splats, (_camera(),))
    votes = views.coverage_votes(np.array([True, False, False, False]), 0.35)
    inner, light, shading = votes[1], votes[2], votes[3]
    assert 0.1 < inner.sum() < 0.3, "the inner one shows only what the brow lets through"
    assert inner[1] > 3 * inner[0] and light[1] > 3 * light[0], "both show where the brow draws"
    assert shading[0] > shading[1], "the shading shows mostly beside the brow"
    assert np.all(views.coverage_votes(np.zeros(4, dtype=bool), 0.35)[:, 1] == 0), "no members, no part pixels"
