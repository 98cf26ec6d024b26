"""Edited frames from their original's frame (render/edit.py) against full renders of the edited avatar."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.evaluate import render_set
from faceparts_pipeline.evaluate.protocol import TRANSFER, resolve_settings
from faceparts_pipeline.evaluate.render_set import render_evaluation_set
from faceparts_pipeline.render import orbit_camera, render
from faceparts_pipeline.render.edit import Edit, render_edit
from faceparts_pipeline.render.pictures import avatar_splats
from faceparts_pipeline.render.projection import project, project_cpu
from faceparts_pipeline.swap.transfer import merge_segment


@pytest.fixture(scope="module")
def heads():
    """Two tiny demo heads: 0 has a beard and a mustache, 1 has neither."""
    return [synthesize_avatar(f"tiny_{i:02d}", i, num_gaussians=4000, num_timesteps=3, seed=3) for i in (0, 1)]


def _part(head, names: list[str]):
    table = head.gaussians[head.ground_truth["part"].astype(str).isin(names).to_numpy()].reset_index(drop=True)
    table.attrs = dict(head.gaussians.attrs)
    return table


def test_numba_projection_matches_the_torch_reference(heads):
    splats = avatar_splats(heads[0].gaussians, heads[0].rig, 1)
    camera = orbit_camera(30.0, 5.0, size=96, distance=0.7)
    with torch.no_grad():
        reference = project(splats, camera)
    fused = project_cpu(splats, camera)
    assert len(fused) > 1000
    np.testing.assert_array_equal(fused.index, reference.index.numpy())
    np.testing.assert_array_equal(fused.radius, reference.radius.numpy())
    for name in ("xy", "depth", "rgb", "opacity"):
        np.testing.assert_allclose(getattr(fused, name), getattr(reference, name).numpy(), rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(fused.conic, reference.conic.numpy(), rtol=1e-3, atol=1e-3)


@pytest.mark.parametrize(
    ("strategy", "parts"), [("replacement", ["beard"]), ("overlap", ["mustache"]), ("replacement", ["left_eye"])]
)
def test_edited_frame_is_the_full_render_of_the_edited_avatar(heads, strategy, parts):
    source, target = heads
    result = merge_segment(target.gaussians, _part(source, parts), strategy, n=1, o=0.3)
    camera = orbit_camera(20.0, 5.0, size=96, distance=0.7)
    splats = avatar_splats(target.gaussians, target.rig, 2)
    original = render(splats, camera).to_uint8()
    added = result.merged.iloc[result.transferred].reset_index(drop=True)
    added.attrs = dict(result.merged.attrs)
    opacities = None
    if strategy == "overlap":
        opacities = splats.opacities.numpy().copy()
        logits = result.merged[gt.OPACITY].to_numpy(np.float32)[: int(result.kept.sum())].copy()
        opacities[result.kept] = torch.sigmoid(torch.from_numpy(logits)).numpy()
    edit = Edit(result.kept, avatar_splats(added, target.rig, 2), opacities)
    image, redone = render_edit(project_cpu(splats, camera), original, edit, camera, (1.0, 1.0, 1.0))
    full = render(avatar_splats(result.merged, target.rig, 2), camera).to_uint8()
    assert 0.0 < redone < 1.0  # some tiles were composited again, not all
    np.testing.assert_array_equal(image, full)
    assert not np.array_equal(image, original)


def _evaluation_inputs(heads, classes):
    """Both tiny heads as evaluate sees them (tiny_00's true parts as its segments) and a plan of ``classes``."""
    source = heads[0]
    data = {
        h.gaussians.attrs[gt.ATTR_AVATAR]: {"point_cloud": h.gaussians, "rig": h.rig, "segment_gaussians": None} for h in heads
    }
    members = source.gaussians.copy()
    members.insert(0, "segment_id", source.ground_truth["part"].astype(str).to_numpy())
    data["tiny_00"]["segment_gaussians"] = members
    plan = [
        {"name": f"tiny_00__{c}__tiny_01", "kind": TRANSFER, "class": c, "source": "tiny_00", "segments": s, "target": "tiny_01"}
        for c, s in classes
    ]
    return data, plan


def test_evaluation_set_edits_equal_full_renders_and_originals_render_once(heads, monkeypatch):
    source, target = heads
    data, plan = _evaluation_inputs(heads, (("beard", ["beard"]), ("eyes", ["left_eye", "right_eye"])))
    settings = resolve_settings({"timesteps": 2, "image_size": 64})
    calls = []
    real = render_set.render
    monkeypatch.setattr(render_set, "render", lambda *a, **k: calls.append(1) or real(*a, **k))
    frames = render_evaluation_set(plan, data.__getitem__, settings)
    images = {key: frames[key]() for key in sorted(frames)}  # Kedro's save order: edits before originals
    assert len(calls) == 2 * 2 * 2  # the originals' frames (2 avatars x 2 timesteps x 2 views), each once
    cameras = render_set.evaluation_cameras(target.rig, target.gaussians, settings)
    steps = render_set.evaluation_timesteps(target.rig, 2)
    for pair in plan:
        merged = merge_segment(target.gaussians, _part(source, pair["segments"]), "replacement", n=2).merged
        for t in steps:
            for view, camera in cameras.items():
                full = real(avatar_splats(merged, target.rig, t), camera).to_uint8()
                np.testing.assert_array_equal(images[f"edited/{pair['name']}/t{t:03d}_{view}"], full)


def test_a_targets_splats_are_built_once_per_timestep_for_all_its_pairs(heads, monkeypatch):
    """Frames come pair by pair (Kedro's save order); the target's splats of a timestep serve every pair."""
    target = heads[1]
    classes = (("beard", ["beard"]), ("eyes", ["left_eye", "right_eye"]), ("mustache", ["mustache"]))
    data, plan = _evaluation_inputs(heads, classes)
    settings = resolve_settings({"timesteps": 3, "image_size": 48})
    built = []
    real = render_set.avatar_splats

    def counted(table, rig, t, *args):
        built.append((len(table), t))
        return real(table, rig, t, *args)

    monkeypatch.setattr(render_set, "avatar_splats", counted)
    frames = render_evaluation_set(plan, data.__getitem__, settings, originals=["tiny_01"])
    for key in sorted(frames):
        frames[key]()
    of_target = [t for n, t in built if n == len(target.gaussians)]
    assert sorted(of_target) == render_set.evaluation_timesteps(target.rig, 3)  # each timestep once, not once per pair
