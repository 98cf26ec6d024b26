"""The share of each Gaussian a render shows: whole when alone, the rest of what a front Gaussian lets through."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.render.visibility import most_shown_share, shown_share
from tests.render.test_renderer import _camera, _splats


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
