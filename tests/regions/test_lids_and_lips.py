"""The two issue-13 region rules on small cases: eyeball Gaussians that draw the lids, and the grown lip contour."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import trimesh

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.regions import FaceLandmarker, find_regions
from faceparts_pipeline.regions.find import lid_gaussians
from faceparts_pipeline.regions.grow import GrowRules
from faceparts_pipeline.regions.lift import Surface
from faceparts_pipeline.render.camera import Camera, look_at


def _lid_and_eyeball():
    """A lid: a 4 x 4 grid of faces at z=0 spanning x, y in [-1, 1], a hole-free sheet (the main piece); behind it at
    z=-0.5 a small 2-face eyeball piece, and a second eyeball piece beside the lid (x=3), seen by the camera."""
    g = np.linspace(-1, 1, 5)
    grid = np.array([[x, y, 0.0] for y in g for x in g])
    faces = [[r * 5 + c, r * 5 + c + 1, (r + 1) * 5 + c] for r in range(4) for c in range(4)]
    faces += [[r * 5 + c + 1, (r + 1) * 5 + c + 1, (r + 1) * 5 + c] for r in range(4) for c in range(4)]
    ball = np.array([[-0.2, -0.2, -0.5], [0.2, -0.2, -0.5], [0.2, 0.2, -0.5], [-0.2, 0.2, -0.5]])
    beside = ball + [3.0, 0.0, 0.0]
    vertices = np.concatenate([grid, ball, beside])
    faces += [[25, 26, 27], [25, 27, 28], [29, 30, 31], [29, 31, 32]]
    faces = np.asarray(faces)
    pieces = np.array([0] * 32 + [1, 1, 2, 2])
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    surface = Surface("face", vertices[faces].mean(axis=1), np.asarray(mesh.face_normals), None, mesh=mesh)
    return surface, faces, pieces


def test_only_opaque_eyeball_gaussians_hidden_behind_the_lids_draw_the_lids():
    surface, faces, pieces = _lid_and_eyeball()
    # Gaussians: on the hidden eyeball, opaque (draws the lid) and nearly transparent (the eyeball's own);
    # on the eyeball beside the lid, opaque but in plain view (it is the eye); one on the lid itself
    binding = np.array([32, 33, 34, 0])
    opacity = np.array([0.05, 0.001, 0.05, 0.9])
    positions = surface.points[binding]
    table = pd.DataFrame({gt.BINDING: binding.astype(np.float32), gt.OPACITY: np.log(opacity / (1 - opacity))})
    placed = pd.DataFrame(positions, columns=gt.POSITION)
    eye_faces = np.isin(np.arange(len(faces)), [32, 33, 34, 35])
    cameras = [
        Camera(200, 200, 200.0, 200.0, 100.0, 100.0, look_at(np.array([x, 0.0, 8.0]), np.array([x, 0.0, 0.0])))
        for x in (0.0, 0.3)
    ]
    lids = lid_gaussians(table, placed, surface, pieces, eye_faces, cameras, min_opacity=0.006)
    assert lids.tolist() == [True, False, False, False]
    # a Gaussian only counts when every view sees it behind the lids: a camera beside the lid sees it
    side = Camera(200, 200, 200.0, 200.0, 100.0, 100.0, look_at(np.array([0.0, 0.0, -8.0]), np.array([0.0, 0.0, 0.0])))
    assert not lid_gaussians(table, placed, surface, pieces, eye_faces, [*cameras, side], 0.006).any()
    # the default is the rule as parameters_regions.yml runs it; 0 switches it off
    assert GrowRules().lid_min_opacity == 0.006 and GrowRules(lid_min_opacity=0.0).lid_min_opacity == 0.0


@pytest.fixture(scope="module")
def demo_regions():
    demo = synthesize_avatar("demo_00", 0, num_gaussians=20000, num_timesteps=2, seed=0)
    with FaceLandmarker() as model:
        plain = find_regions(demo.gaussians, demo.rig, model, rules=GrowRules(lips_grow=0.0), use_rig_regions=False)
        grown = find_regions(demo.gaussians, demo.rig, model, rules=GrowRules(lips_grow=0.05), use_rig_regions=False)
    return plain, grown


def test_a_grown_lip_contour_takes_the_lips_and_a_rim_round_them(demo_regions):
    plain, grown = demo_regions
    lips, wider = plain.labels == "lips", grown.labels == "lips"
    assert lips.sum() > 20
    assert wider.sum() > lips.sum()
    assert (wider & lips).sum() >= 0.95 * lips.sum()  # the rim is added, the lips themselves stay (nose/brows may overlap)


def test_a_gaussian_on_a_landmark_skin_face_takes_the_brow_its_own_position_lies_in():
    from faceparts_pipeline.regions.find import ORIGIN_LANDMARKS, ORIGIN_RIG, brows_by_position  # noqa: PLC0415

    face = np.array(["skin", "forehead", "left_brow", "skin", "left_eye", "skin", "skin"], dtype=object)
    origin = np.array([ORIGIN_LANDMARKS] * 5 + [ORIGIN_RIG, ORIGIN_LANDMARKS], dtype=object)
    own = np.array(["left_brow", "right_brow", "left_brow", "skin", "left_brow", "left_brow", "left_brow"], dtype=object)
    far = np.array([False] * 6 + [True])
    got = brows_by_position(face, origin, own, far)
    # a brow's tail on a skin face and a brow over the forehead's edge are brow; a brow face keeps its brow
    assert list(got[:3]) == ["left_brow", "right_brow", "left_brow"]
    # not: a Gaussian whose own position is skin, one on an eye face, one on a rig's face, one far from its face
    assert list(got[3:]) == ["", "", "", ""]
