"""The procedural head: one topology, plausible anatomy, a moving rig, named regions."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.demo import head_mesh as hm
from faceparts_pipeline.demo.avatars import build_rig, reference_regions
from faceparts_pipeline.demo.motion import motion_sequence
from faceparts_pipeline.globalize import face_frames

REQUIRED_REGIONS = {
    "scalp",
    "left_brow",
    "right_brow",
    "left_eye",
    "right_eye",
    "nose",
    "lips",
    "beard_zone",
    "mustache_zone",
    "left_cheek",
    "right_cheek",
    "neck",
    "clothing",
    "forehead",
    "left_ear",
    "right_ear",
}


@pytest.fixture(scope="module")
def regions():
    return reference_regions()


def test_every_identity_has_the_same_topology():
    rng = np.random.default_rng(0)
    meshes = [hm.build_head(hm.sample_identity(rng)) for _ in range(3)]
    for mesh in meshes[1:]:
        np.testing.assert_array_equal(mesh.faces, meshes[0].faces)
        assert mesh.vertices.shape == meshes[0].vertices.shape
        assert not np.allclose(mesh.vertices, meshes[0].vertices)
    assert 10_000 <= len(meshes[0].faces) <= 30_000
    assert set(meshes[0].face_part) == {"head", "neck", "shoulders", "left_eye", "right_eye"}


def test_normals_point_outwards_and_faces_are_not_degenerate():
    mesh = hm.build_head(hm.Identity())
    frames = face_frames(mesh.vertices, mesh.faces)
    assert (frames.scales > 1e-5).all() and np.isfinite(frames.rotations).all()
    body = np.isin(mesh.face_part, ["neck", "shoulders"])
    out = frames.centers.copy()
    out[body, 1] = 0.0  # the neck and shoulders face away from the body's vertical axis
    facing = np.einsum("ij,ij->i", frames.rotations[:, :, 1], out - np.where(body[:, None], [0, 0, -0.012], 0))
    head = mesh.face_part == "head"
    assert (facing[head] > 0).mean() > 0.97 and (facing[body] > 0).mean() > 0.97


def test_anatomy_is_where_a_face_has_it():
    ident = hm.Identity()
    mesh = hm.build_head(ident)
    v = mesh.vertices[mesh.vertex_part == "head"]
    front = v[v[:, 2] > 0]
    nose_tip = front[np.argmax(front[:, 2])]
    assert abs(nose_tip[0]) < 0.005 and hm.NOSE_TIP - 0.01 < nose_tip[1] < hm.EYE_LEVEL  # the nose sticks out most
    assert v[:, 1].max() == pytest.approx(ident.crown_height, abs=1e-6)
    for side, name in ((1, "left_eye"), (-1, "right_eye")):
        eye = mesh.vertices[mesh.vertex_part == name]
        assert np.sign(eye[:, 0].mean()) == side and abs(eye[:, 1].mean() - hm.EYE_LEVEL) < 0.01
    shoulders = mesh.vertices[mesh.vertex_part == "shoulders"]
    assert np.ptp(shoulders[:, 0]) > 2.5 * np.ptp(v[:, 0]) * 0.5  # shoulders much wider than the head


def test_regions_are_named_disjoint_and_cover_the_face(regions):
    assert REQUIRED_REGIONS <= set(regions)
    all_faces = np.concatenate(list(regions.values()))
    assert len(all_faces) == len(np.unique(all_faces))
    mesh = hm.build_head(hm.Identity())
    centres = mesh.vertices[mesh.faces].mean(axis=1)
    assert (centres[regions["left_brow"], 0] > 0).all() and (centres[regions["right_brow"], 0] < 0).all()
    assert centres[regions["scalp"], 1].mean() > centres[regions["beard_zone"], 1].mean() + 0.08
    assert centres[regions["mustache_zone"], 1].mean() > centres[regions["lips"], 1].mean()


def test_rig_moves_jaw_head_and_brows_but_not_shoulders(regions):
    rig, mesh = build_rig(hm.Identity(), 24, regions)
    assert rig.num_timesteps >= 20 and rig.neutral_timestep == 0
    np.testing.assert_allclose(rig.vertices[0], mesh.vertices, atol=1e-6)
    poses = motion_sequence(24)
    chin = mesh.faces[regions["beard_zone"]].ravel()
    jaw_t = int(np.argmax([p.jaw for p in poses]))
    assert (rig.vertices[jaw_t, chin, 1] - rig.vertices[0, chin, 1]).mean() < -0.003  # the chin drops
    yaw_t = int(np.argmax([abs(p.yaw) for p in poses]))
    nose = mesh.faces[regions["nose"]].ravel()
    assert abs((rig.vertices[yaw_t, nose, 0] - rig.vertices[0, nose, 0]).mean()) > 0.02  # the head turns
    brow_t = int(np.argmax([p.brow for p in poses]))
    brows = mesh.faces[regions["left_brow"]].ravel()
    assert (rig.vertices[brow_t, brows, 1] - rig.vertices[0, brows, 1]).mean() > 0.003
    low = mesh.vertices[:, 1] < -0.2
    np.testing.assert_allclose(rig.vertices[:, low], np.broadcast_to(mesh.vertices[low], rig.vertices[:, low].shape), atol=1e-6)
