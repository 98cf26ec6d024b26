"""The transfer strategies, topology checks and animation-following, on real demo avatars."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.transfer import check_topology, landing_fraction, merge_segment, same_region_fraction, transplant_rig


@pytest.fixture(scope="module")
def pair():
    source = synthesize_avatar("src", 0, 3000, 4, seed=5)  # bearded
    target = synthesize_avatar("tgt", 1, 3000, 4, seed=5)  # beardless
    beard = (source.ground_truth["part"] == "beard").to_numpy()
    segment = source.gaussians[beard].reset_index(drop=True)
    segment.attrs = dict(source.gaussians.attrs)
    return source, target, segment


def test_replacement_removes_exactly_the_crowded_triangles(pair):
    _, target, segment = pair
    n = 2
    result = merge_segment(target.gaussians, segment, "replacement", n=n)
    counts = segment[gt.BINDING].value_counts()
    crowded = set(counts[counts > n].index)
    tgt_binding = target.gaussians[gt.BINDING].to_numpy()
    kept = ~np.isin(tgt_binding, list(crowded))
    merged = result.merged
    assert len(merged) == kept.sum() + len(segment)
    np.testing.assert_array_equal(merged.iloc[: kept.sum()].to_numpy(), target.gaussians[kept].to_numpy())  # untouched
    np.testing.assert_array_equal(merged.iloc[result.transferred].to_numpy(), segment.to_numpy())  # as in the source
    assert result.changes["removed"].sum() == (~kept).sum()
    assert set(result.changes.loc[result.changes["removed"] > 0, "face"]) <= crowded


def test_overlap_scales_activated_opacity_and_nothing_else(pair):
    _, target, segment = pair
    result = merge_segment(target.gaussians, segment, "overlap", o=0.25)
    before = target.gaussians
    after = result.merged.iloc[: len(before)]
    receiving = np.isin(before[gt.BINDING], segment[gt.BINDING].unique())
    sig = lambda x: 1 / (1 + np.exp(-x.astype(np.float64)))
    np.testing.assert_allclose(
        sig(after.loc[receiving, gt.OPACITY].to_numpy()), 0.25 * sig(before.loc[receiving, gt.OPACITY].to_numpy()), rtol=1e-5
    )
    np.testing.assert_array_equal(after.loc[~receiving].to_numpy(), before.loc[~receiving].to_numpy())
    others = [c for c in before.columns if c != gt.OPACITY]
    np.testing.assert_array_equal(after[others].to_numpy(), before[others].to_numpy())
    assert len(result.merged) == len(before) + len(segment) and result.changes["removed"].sum() == 0


def test_merged_avatar_follows_the_target_rig(pair):
    _, target, segment = pair
    result = merge_segment(target.gaussians, segment, "replacement", n=2)
    for t in range(target.rig.num_timesteps):
        merged_world = globalize(result.merged, target.rig, t).iloc[result.transferred]
        expected = globalize(segment, target.rig, t)  # the segment placed by the target's face frames at t
        np.testing.assert_allclose(merged_world[gt.POSITION].to_numpy(), expected[gt.POSITION].to_numpy(), atol=1e-6)
    moved = globalize(result.merged, target.rig, 1).iloc[result.transferred][gt.POSITION].to_numpy()
    still = globalize(result.merged, target.rig, 0).iloc[result.transferred][gt.POSITION].to_numpy()
    assert np.abs(moved - still).max() > 1e-3  # and it moves with the jaw and head
    assert landing_fraction(segment[gt.BINDING].to_numpy(), target.rig, ["beard_zone"]) > 0.99


def test_same_region_fraction_counts_faces_whose_region_agrees_on_both_heads():
    source = np.array(["beard_zone", "left_cheek", "neck", "lips"], dtype=object)
    target = np.array(["beard_zone", "beard_zone", "neck", "mustache_zone"], dtype=object)
    assert same_region_fraction(np.array([0, 0, 1, 2]), source, target) == 0.75  # face 1 is cheek on one, zone on the other
    assert same_region_fraction(np.array([3]), source, target) == 0.0
    assert same_region_fraction(np.array([], dtype=np.int64), source, target) == 0.0


def test_mismatched_topology_is_refused_naming_both(pair):
    source, target, _ = pair
    other = Rig(faces=target.rig.faces[:-10], vertices=target.rig.vertices)
    with pytest.raises(AvatarInputError, match=r"src -> tgt.*same mesh topology"):
        check_topology(source.rig, other, "src", "tgt")
    check_topology(source.rig, target.rig, "src", "tgt")
    plain = target.gaussians.drop(columns=gt.BINDING)
    with pytest.raises(AvatarInputError, match="binding_0"):
        merge_segment(plain, pair[2])


def test_bad_strategy_parameters(pair):
    _, target, segment = pair
    with pytest.raises(ValueError, match="strategy"):
        merge_segment(target.gaussians, segment, "paste")
    with pytest.raises(ValueError, match="'o'"):
        merge_segment(target.gaussians, segment, "overlap", o=1.5)
    with pytest.raises(ValueError, match="'n'"):
        merge_segment(target.gaussians, segment, "replacement", n=-1)


def test_hair_transplant_moves_only_the_region_and_keeps_it_animated(pair):
    source, target, _ = pair
    faces = source.rig.regions["scalp"]
    rig = transplant_rig(source.rig, target.rig, faces)
    region = np.unique(target.rig.faces[faces])
    outside = np.setdiff1d(np.arange(target.rig.num_vertices), region)
    np.testing.assert_array_equal(rig.vertices[:, outside], target.rig.vertices[:, outside])
    neutral = target.rig.neutral_timestep
    np.testing.assert_allclose(rig.vertices[neutral, region], source.rig.vertices[neutral, region], atol=1e-5)
    # away from neutral the region still moves with the target's head
    assert max(np.abs(rig.vertices[t, region] - rig.vertices[neutral, region]).max() for t in range(rig.num_timesteps)) > 1e-3
