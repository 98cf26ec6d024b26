"""globalize / localize: docs/architecture.md ("Avatar representation") exactly, hand-checked, and round trips."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import face_frames, globalize, localize
from faceparts_pipeline.rig import Rig
from tests.conftest import random_table


def _one_face_rig(v0, v1, v2) -> Rig:
    return Rig(faces=np.array([[0, 1, 2]]), vertices=np.array([[v0, v1, v2]], dtype=np.float32))


def _single(mu, log_scale, quat, binding=0):
    table = random_table(1, 0, 1)
    table[gt.POSITION] = np.array([mu], dtype=np.float32)
    table[gt.SCALE] = np.array([log_scale], dtype=np.float32)
    table[gt.ROTATION] = np.array([quat], dtype=np.float32)
    table[gt.BINDING] = np.array([binding], dtype=np.int32)
    return table


def test_hand_computed_axis_aligned_triangle():
    # a0 = x, normal a1 = y, a2 = z; k = (|v1-v0| + height)/2 = (2 + 3)/2; c = centroid
    rig = _one_face_rig((0, 0, 0), (2, 0, 0), (0, 0, -3))
    frames = face_frames(rig.vertices[0], rig.faces)
    np.testing.assert_allclose(frames.rotations[0], np.eye(3), atol=1e-12)
    assert frames.scales[0] == pytest.approx(2.5)
    out = globalize(_single((1, 2, 3), np.log([0.1, 0.2, 0.4]), (2, 0, 0, 0)), rig, 0)
    np.testing.assert_allclose(out[gt.POSITION].to_numpy()[0], [2.5 + 2 / 3, 5.0, 7.5 - 1.0], rtol=1e-6)
    np.testing.assert_allclose(np.exp(out[gt.SCALE].to_numpy()[0]), [0.25, 0.5, 1.0], rtol=1e-6)
    np.testing.assert_allclose(np.abs(out[gt.ROTATION].to_numpy()[0]), [1, 0, 0, 0], atol=1e-7)  # normalised


def test_hand_computed_rotated_triangle():
    # a0 = y, a1 = z, a2 = x: R maps x->y->z, a 120 degree turn about (1,1,1): q = (1/2, 1/2, 1/2, 1/2)
    rig = _one_face_rig((0, 0, 0), (0, 1, 0), (-1, 0, 0))
    frames = face_frames(rig.vertices[0], rig.faces)
    np.testing.assert_allclose(frames.rotations[0], [[0, 0, 1], [1, 0, 0], [0, 1, 0]], atol=1e-12)
    assert np.linalg.det(frames.rotations[0]) == pytest.approx(1.0)
    assert frames.scales[0] == pytest.approx(1.0)
    out = globalize(_single((1, 0, 0), (0, 0, 0), (1, 0, 0, 0)), rig, 0)
    np.testing.assert_allclose(out[gt.POSITION].to_numpy()[0], [-1 / 3, 4 / 3, 0], atol=1e-6)
    q = out[gt.ROTATION].to_numpy()[0]
    np.testing.assert_allclose(q * np.sign(q[0]), [0.5, 0.5, 0.5, 0.5], atol=1e-6)


def test_quaternion_order_is_w_x_y_z_and_face_rotation_applies_first_on_the_left():
    rig = _one_face_rig((0, 0, 0), (0, 1, 0), (-1, 0, 0))
    r_face = face_frames(rig.vertices[0], rig.faces).rotations[0]
    half = np.sqrt(0.5)
    out = globalize(_single((0, 0, 0), (0, 0, 0), (half, half, 0, 0)), rig, 0)  # 90 degrees about local x
    w, x, y, z = out[gt.ROTATION].to_numpy()[0]
    r_global = Rotation.from_quat([x, y, z, w]).as_matrix()
    r_local = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
    np.testing.assert_allclose(r_global, r_face @ r_local, atol=1e-6)
    assert not np.allclose(r_global, r_local @ r_face, atol=1e-3)


@pytest.mark.parametrize("seed", range(5))
def test_random_round_trip_to_float32_precision(seed):
    rng = np.random.default_rng(seed)
    vertices = rng.normal(size=(3, 40, 3)).astype(np.float32)
    faces = np.stack([rng.choice(40, 3, replace=False) for _ in range(60)])
    rig = Rig(faces=faces, vertices=vertices)
    table = random_table(500, 3, 60, seed=seed)
    eps = np.finfo(np.float32).eps
    for t in range(3):
        glob = globalize(table, rig, t)
        back = localize(glob, rig, t)
        # the only loss is rounding the global values to float32: a few ulps of |global| / k
        k = face_frames(vertices[t], faces).scales[table[gt.BINDING].to_numpy()]
        bound = (
            4 * eps * (np.abs(glob[gt.POSITION].to_numpy()).max(axis=1) / k + np.abs(table[gt.POSITION].to_numpy()).max(axis=1))
        )
        assert (np.abs(back[gt.POSITION].to_numpy() - table[gt.POSITION].to_numpy()).max(axis=1) <= bound).all()
        np.testing.assert_allclose(back[gt.SCALE], table[gt.SCALE], atol=8 * eps * (1 + np.abs(table[gt.SCALE].to_numpy()).max()))
        q0 = table[gt.ROTATION].to_numpy(np.float64)
        q0 = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
        q1 = back[gt.ROTATION].to_numpy(np.float64)
        np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", q0, q1)), 1.0, atol=1e-6)
        for name in [gt.OPACITY, *gt.F_DC, "f_rest_44", gt.BINDING]:
            np.testing.assert_array_equal(back[name], table[name])


def test_globalize_keeps_attrs_and_marks_frame():
    rig = _one_face_rig((0, 0, 0), (1, 0, 0), (0, 1, 0))
    out = globalize(random_table(3, 1, 1), rig, 0)
    assert out.attrs[gt.ATTR_FRAME] == "global" and out.attrs[gt.ATTR_AVATAR] == "random"
    assert all(out[c].dtype == np.float32 for c in gt.POSITION + gt.SCALE + gt.ROTATION)


def test_binding_out_of_range_names_field_and_file():
    rig = _one_face_rig((0, 0, 0), (1, 0, 0), (0, 1, 0))
    table = random_table(3, 0, 1)
    table.attrs[gt.ATTR_SOURCE] = "avatars/x/point_cloud.ply"
    table.loc[1, gt.BINDING] = 7
    with pytest.raises(AvatarInputError, match=r"avatars/x/point_cloud.ply, field 'binding_0'.*0\.\.0.*found 7"):
        globalize(table, rig, 0)


def test_degenerate_face_is_reported():
    rig = _one_face_rig((0, 0, 0), (1, 0, 0), (2, 0, 0))
    with pytest.raises(AvatarInputError, match="degenerate"):
        globalize(random_table(2, 0, 1), rig, 0)


def test_plain_3dgs_is_already_global():
    table = random_table(10, 2, None)
    out = globalize(table, None, 0)
    np.testing.assert_array_equal(out.to_numpy(), table.to_numpy())
    assert out.attrs[gt.ATTR_FRAME] == "global"
