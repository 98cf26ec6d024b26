"""Synthetic avatars: deterministic, on the rig's surface, parts with real-looking statistics."""

from __future__ import annotations

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import facial_hair, synthesize_avatar
from faceparts_pipeline.globalize import face_frames, globalize


def test_same_seed_same_avatar_other_seed_other_avatar(tiny_avatar):
    again = synthesize_avatar("tiny_00", 0, num_gaussians=3000, num_timesteps=4, seed=3)
    pd.testing.assert_frame_equal(again.gaussians, tiny_avatar.gaussians)
    np.testing.assert_array_equal(again.rig.vertices, tiny_avatar.rig.vertices)
    other = synthesize_avatar("tiny_00", 0, num_gaussians=3000, num_timesteps=4, seed=4)
    assert not np.allclose(other.gaussians["x"].to_numpy()[:100], tiny_avatar.gaussians["x"].to_numpy()[:100])


def test_table_is_a_valid_rigged_sh3_avatar(tiny_avatar):
    table = tiny_avatar.gaussians
    gt.validate_table(table)
    assert gt.sh_degree_of(table) == 3 and gt.BINDING in table.columns
    assert table[gt.BINDING].max() < tiny_avatar.rig.num_faces
    assert len(tiny_avatar.ground_truth) == len(table)


def test_default_pattern_has_two_beards_and_two_mustaches():
    pattern = [facial_hair(i) for i in range(6)]
    assert sum(b for b, _ in pattern) >= 2 and sum(m for _, m in pattern) >= 2
    assert any(not b for b, _ in pattern)  # a beardless target exists


def test_parts_present_and_facial_hair_follows_pattern():
    for index in range(4):
        avatar = synthesize_avatar(f"a{index}", index, 4000, 2, seed=1)
        parts = set(avatar.ground_truth["part"].astype(str))
        beard, mustache = facial_hair(index)
        assert {"skin", "hair", "clothing", "left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips"} <= parts
        assert ("beard" in parts) == beard and ("mustache" in parts) == mustache


def _stats(avatar, part):
    g = globalize(avatar.gaussians, avatar.rig, 0)
    mask = (avatar.ground_truth["part"] == part).to_numpy()
    s = np.sort(np.exp(g[gt.SCALE].to_numpy()[mask]), axis=1)
    opacity = 1 / (1 + np.exp(-g[gt.OPACITY].to_numpy()[mask]))
    return s, opacity


def test_hair_is_thin_and_elongated_skin_is_flat_and_wide(tiny_avatar):
    hair, hair_opacity = _stats(tiny_avatar, "hair")
    beard, _ = _stats(tiny_avatar, "beard")
    skin, skin_opacity = _stats(tiny_avatar, "skin")
    for strands in (hair, beard):
        assert np.median(strands[:, 2] / strands[:, 1]) > 4  # one long axis
        assert np.median(strands[:, 1] / strands[:, 0]) < 2  # round cross-section
    assert np.median(skin[:, 2] / skin[:, 1]) < 2  # two wide axes
    assert np.median(skin[:, 1] / skin[:, 0]) > 4  # flat
    assert hair_opacity.mean() < skin_opacity.mean() - 0.1


def test_part_colours_differ(tiny_avatar):
    rgb = gt.rgb_from_dc(tiny_avatar.gaussians[gt.F_DC].to_numpy())
    part = tiny_avatar.ground_truth["part"].astype(str).to_numpy()
    mean = {p: rgb[part == p].mean(axis=0) for p in ("skin", "hair", "lips", "clothing")}
    for a in mean:
        for b in mean:
            if a < b:
                assert np.abs(mean[a] - mean[b]).max() > 0.08, (a, b)
    eyes = rgb[part == "left_eye"]
    assert eyes.max(axis=1).max() > 4 * eyes.max(axis=1).min()  # sclera and iris much lighter than the pupil


def test_globalized_gaussians_lie_on_or_near_the_rig_surface(tiny_avatar):
    rig = tiny_avatar.rig
    part = tiny_avatar.ground_truth["part"].astype(str).to_numpy()
    for t in range(rig.num_timesteps):
        g = globalize(tiny_avatar.gaussians, rig, t)
        frames = face_frames(rig.vertices_at(t), rig.faces)
        b = g[gt.BINDING].to_numpy()
        offset = g[gt.POSITION].to_numpy() - frames.centers[b]
        height = np.einsum("ij,ij->i", offset, frames.rotations[b, :, 1])  # along the face normal
        flat = np.isin(part, ["skin", "lips", "clothing", "left_eye", "right_eye"])
        assert np.abs(height[flat]).max() < 0.0015
        assert height[~flat].min() > -0.0015 and height[~flat].max() < 0.016  # hair stands off the scalp
        tri = rig.vertices_at(t)[rig.faces[b]]
        radius = np.linalg.norm(tri - frames.centers[b][:, None], axis=2).max(axis=1)
        # in the plane, a Gaussian sits on its triangle (on the neutral mesh; deformed triangles shear)
        slack = 1.0 if t == rig.neutral_timestep else 2.0
        assert (np.linalg.norm(offset - height[:, None] * frames.rotations[b, :, 1], axis=1) <= slack * radius + 1e-6).all()
