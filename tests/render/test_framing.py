"""Cameras placed from the avatar: the same head anywhere, at any scale, renders the same pictures."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.framing import cameras_from_params, framed_camera, head_frame, head_frame_of_points
from faceparts_pipeline.render.pictures import avatar_splats
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.rig import Rig

VIEWS = {"front": (0.0, 0.0), "three_quarter": (40.0, 5.0), "side": (90.0, 0.0)}
PARAMS = {"image_size": 64, "distance": 3.2, "views": VIEWS}


def _moved(rig: Rig, shift: tuple[float, float, float], scale: float) -> Rig:
    return Rig(rig.faces, (rig.vertices * scale + np.asarray(shift)).astype(np.float32), rig.regions, rig.neutral_timestep)


def _renders(table, rig, params=PARAMS, timestep: int = 2) -> list[np.ndarray]:
    cameras = cameras_from_params(rig, table, params)
    splats = avatar_splats(table, rig, timestep)
    return [render(splats, cam).to_uint8().astype(np.int16) for cam in cameras.values()]


def test_a_moved_and_scaled_avatar_renders_the_same_pictures(tiny_avatar):
    table, rig = tiny_avatar.gaussians, tiny_avatar.rig
    moved = _moved(rig, (0.0, 1.6, 0.3), 100.0)  # a LAM-like placement, in centimetres
    before, after = _renders(table, rig), _renders(table, moved)
    for a, b in zip(before, after, strict=True):
        head = (a < 250).any(axis=-1)
        assert head.mean() > 0.05  # the head is in the picture, not a blank frame
        assert np.abs(a - b).max() <= 2  # same picture up to float rounding


def test_the_head_frame_follows_the_mesh(tiny_avatar):
    rig = tiny_avatar.rig
    frame, moved = head_frame(rig), head_frame(_moved(rig, (0.0, 1.6, 0.3), 100.0))
    assert moved.size == pytest.approx(100.0 * frame.size, rel=1e-4)
    assert moved.centre == pytest.approx(100.0 * frame.centre + np.array([0.0, 1.6, 0.3]), abs=1e-3)
    assert 0.15 < frame.size < 0.35  # the demo head is ~23 cm crown to chin, its shoulders excluded
    neutral = rig.vertices_at(rig.neutral_timestep)
    assert frame.centre[1] > np.percentile(neutral[:, 1], 50)  # above the neck and shoulders
    np.testing.assert_allclose(frame.left, [1.0, 0.0, 0.0])


def test_a_y_down_capture_is_framed_with_its_up_setting(tiny_avatar):
    plain = globalize(tiny_avatar.gaussians, tiny_avatar.rig, 0).drop(columns=[gt.BINDING])
    plain[gt.rest_columns(gt.sh_degree_of(plain))] = 0.0  # view-dependent colour would need its SH rotated too
    flipped = plain.copy()
    flipped[["y", "z"]] = -flipped[["y", "z"]]  # a 180-degree turn about x: y down, face towards -z
    quats = flipped[gt.ROTATION].to_numpy(np.float64)
    w, x, y, z = quats.T
    flipped[gt.ROTATION] = np.stack([-x, w, -z, y], axis=1).astype(np.float32)  # (0, 1, 0, 0) (x) q
    upright = _renders(plain, None, timestep=0)
    turned = _renders(flipped, None, {**PARAMS, "up": [0, -1, 0], "front": [0, 0, -1]}, timestep=0)
    for a, b in zip(upright, turned, strict=True):
        assert np.abs(a - b).max() <= 2


def test_framing_refuses_bad_axes_and_too_few_points():
    with pytest.raises(ValueError, match="non-parallel"):
        head_frame_of_points(np.random.default_rng(0).normal(size=(50, 3)), up=(0, 1, 0), front=(0, 2, 0))
    with pytest.raises(ValueError, match="at least 4 points"):
        head_frame_of_points(np.zeros((2, 3)))


def test_yaw_90_looks_at_the_avatars_left_side(tiny_avatar):
    frame = head_frame(tiny_avatar.rig)
    camera = framed_camera(frame, 90.0, 0.0, 3.0, size=32)
    assert camera.position[0] > frame.centre[0] + 2.5 * frame.size  # +x is the avatar's left
