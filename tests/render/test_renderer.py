"""The CPU splatting renderer against answers worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.render import Camera, Splats, orbit_camera, render, splats_from_table, standard_views
from faceparts_pipeline.render.projection import LOW_PASS
from faceparts_pipeline.render.sh import C0, C1
from tests.conftest import random_table

SIZE, FOCAL = 101, 500.0


def _camera(w2c: np.ndarray | None = None) -> Camera:
    # pixel centres sit at integer + 0.5, so cx = 50.5 puts the optical axis on pixel (50, 50)'s centre
    return Camera(SIZE, SIZE, FOCAL, FOCAL, SIZE / 2, SIZE / 2, np.eye(4) if w2c is None else w2c)


def _splats(means, scales, opacities, rgb, quats=None, sh_rest=None) -> Splats:
    n = len(means)
    degree_terms = 1 if sh_rest is None else 1 + sh_rest.shape[1]
    sh = torch.zeros((n, degree_terms, 3))
    sh[:, 0] = (torch.tensor(rgb, dtype=torch.float32) - 0.5) / C0
    if sh_rest is not None:
        sh[:, 1:] = torch.as_tensor(sh_rest, dtype=torch.float32)
    quats = torch.tensor([[1.0, 0, 0, 0]] * n) if quats is None else torch.as_tensor(quats, dtype=torch.float32)
    return Splats(
        torch.tensor(means, dtype=torch.float32),
        quats,
        torch.tensor(scales, dtype=torch.float32),
        torch.tensor(opacities, dtype=torch.float32),
        sh,
    )


def test_isotropic_gaussian_centre_colour_and_one_sigma_radius():
    scale, depth, opacity = 0.01, 1.0, 0.8
    image = render(_splats([[0, 0, depth]], [[scale] * 3], [opacity], [[1.0, 0.0, 0.0]]), _camera(), background=(0, 0, 0))
    np.testing.assert_allclose(image.rgb[50, 50], [opacity, 0, 0], atol=1e-5)
    sigma_px = np.sqrt((FOCAL * scale / depth) ** 2 + LOW_PASS)  # EWA: f s / z, plus the low-pass filter
    for dx in (3, 5, 8):
        expected = opacity * np.exp(-0.5 * dx**2 / sigma_px**2)
        assert image.alpha[50, 50 + dx] == pytest.approx(expected, abs=1e-4)
        assert image.alpha[50 - dx, 50] == pytest.approx(expected, abs=1e-4)
    row = image.alpha[50, 50:]
    one_sigma = np.interp(opacity * np.exp(-0.5), row[::-1], np.arange(len(row))[::-1])
    assert one_sigma == pytest.approx(sigma_px, abs=0.05)
    assert image.alpha[0, 0] == 0.0 and np.all(image.rgb[0, 0] == 0.0)


@pytest.mark.parametrize("opacity", [0.9, 0.05, 1.0 / 255.0])
def test_a_gaussian_ends_where_its_alpha_falls_below_one_255th(opacity):
    """Every pixel with opacity * exp(power) >= 1/255 is drawn at that alpha, every other one is left out
    (the compositor skips the exp below that exponent: it must not lose a pixel at the edge)."""
    scale, depth = 0.01, 1.0
    image = render(_splats([[0, 0, depth]], [[scale] * 3], [opacity], [[1.0, 1.0, 1.0]]), _camera(), background=(0, 0, 0))
    sigma_px = np.sqrt((FOCAL * scale / depth) ** 2 + LOW_PASS)
    ys, xs = np.mgrid[0:SIZE, 0:SIZE]
    expected = opacity * np.exp(-0.5 * ((xs + 0.5 - SIZE / 2) ** 2 + (ys + 0.5 - SIZE / 2) ** 2) / sigma_px**2)
    drawn = expected >= 1.0 / 255.0 + 1e-6
    skipped = expected < 1.0 / 255.0 - 1e-6
    assert drawn.sum() >= (1 if opacity > 1.0 / 255.0 else 0)
    np.testing.assert_allclose(image.alpha[drawn], np.minimum(expected[drawn], 0.99), rtol=1e-3)
    assert np.all(image.alpha[skipped] == 0.0)


def test_two_overlapping_gaussians_composite_in_depth_order():
    front = ([0, 0, 1.0], [0.01] * 3, 0.6, [1.0, 0.0, 0.0])
    back = ([0, 0, 2.0], [0.02] * 3, 0.9, [0.0, 0.0, 1.0])
    expected = 0.6 * np.array([1, 0, 0]) + 0.4 * 0.9 * np.array([0, 0, 1]) + 0.4 * 0.1 * np.array([1, 1, 1])
    for order in ([front, back], [back, front]):  # input order must not matter, only depth
        means, scales, opacities, rgb = zip(*order, strict=True)
        image = render(_splats(means, scales, opacities, rgb), _camera())
        np.testing.assert_allclose(image.rgb[50, 50], expected, atol=1e-5)
        assert image.alpha[50, 50] == pytest.approx(1 - 0.4 * 0.1, abs=1e-5)
    behind = render(_splats([[0, 0, 3.0], back[0]], [[0.01] * 3, back[1]], [0.6, 0.9], [front[3], back[3]]), _camera())
    assert behind.rgb[50, 50, 2] > behind.rgb[50, 50, 0]  # the red one moved behind: blue wins


def test_sh_degree_one_colour_follows_view_direction():
    rest = np.zeros((1, 3, 3))
    rest[0, :, 0] = [0.2, -0.3, 0.4]  # band-1 coefficients of the red channel (Y_1^-1, Y_1^0, Y_1^1)
    splats = _splats([[0, 0, 0]], [[0.02] * 3], [0.99], [[0.4, 0.4, 0.4]], sh_rest=rest)
    for yaw, direction in ((0.0, (0, 0, -1)), (90.0, (-1, 0, 0)), (180.0, (0, 0, 1))):
        cam = orbit_camera(yaw, 0.0, distance=1.0, target=(0, 0, 0), size=SIZE)
        x, y, z = direction
        red = 0.4 + (-C1 * y * 0.2 + C1 * z * -0.3 - C1 * x * 0.4)
        image = render(splats, cam, background=(0, 0, 0))
        assert image.rgb[50, 50, 0] == pytest.approx(0.99 * red, abs=2e-4), yaw
        assert image.rgb[50, 50, 1] == pytest.approx(0.99 * 0.4, abs=2e-4)


def test_rotated_anisotropic_gaussian_footprint_orientation():
    angle = np.deg2rad(30.0)  # about the viewing axis (camera z): image x turns towards image y (down)
    quat = [[np.cos(angle / 2), 0, 0, np.sin(angle / 2)]]
    image = render(_splats([[0, 0, 1.0]], [[0.03, 0.004, 0.004]], [0.9], [[0.0, 0.0, 0.0]], quats=quat), _camera())
    ys, xs = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    w = image.alpha / image.alpha.sum()
    mx, my = (w * xs).sum(), (w * ys).sum()
    cxx, cyy, cxy = (w * (xs - mx) ** 2).sum(), (w * (ys - my) ** 2).sum(), (w * (xs - mx) * (ys - my)).sum()
    orientation = 0.5 * np.degrees(np.arctan2(2 * cxy, cxx - cyy))
    assert orientation == pytest.approx(30.0, abs=1.0)
    assert cxx + cyy > 10 * (np.linalg.eigvalsh([[cxx, cxy], [cxy, cyy]])[0])  # clearly elongated


def test_camera_helpers_frame_the_head():
    views = standard_views(size=64)
    assert set(views) == {"front", "three_quarter", "side"}
    front, side = views["front"], views["side"]
    assert front.position[2] > 0.5 and abs(front.position[0]) < 1e-9  # in front of the face (+z)
    assert side.position[0] > 0.5  # on the subject's left (+x)
    pixels, depth = front.project(np.array([[0.0, -0.02, 0.0], [0.0, 0.1, 0.0]]))
    np.testing.assert_allclose(pixels[0], [32, 32], atol=1e-6)
    assert pixels[1, 1] < 32 and depth[0] == pytest.approx(0.75)  # up in the world is up on screen


def test_table_sh_layout_is_channel_major():
    table = random_table(4, 1, None)
    table.attrs[gt.ATTR_FRAME] = "global"
    splats = splats_from_table(table)
    np.testing.assert_array_equal(splats.sh[:, 1:, 0].numpy(), table[["f_rest_0", "f_rest_1", "f_rest_2"]].to_numpy())
    np.testing.assert_array_equal(splats.sh[:, 1:, 2].numpy(), table[["f_rest_6", "f_rest_7", "f_rest_8"]].to_numpy())
    np.testing.assert_allclose(splats.opacities.numpy(), 1 / (1 + np.exp(-table["opacity"].to_numpy())), rtol=1e-6)
    local = random_table(4, 1, 3)
    with pytest.raises(ValueError, match="globalize"):
        splats_from_table(local)


def test_empty_and_behind_camera_give_background():
    image = render(_splats([[0, 0, -1.0]], [[0.01] * 3], [0.9], [[1.0, 0, 0]]), _camera(), background=(0.2, 0.3, 0.4))
    np.testing.assert_allclose(image.rgb[50, 50], [0.2, 0.3, 0.4], atol=1e-7)
    assert image.alpha.max() == 0.0
