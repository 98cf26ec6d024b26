"""Face regions from MediaPipe landmarks lifted onto the head: demo heads scored against their own regions,
the rig's own (FLAME-named) regions keeping priority, plain captures, and the two real LAM heads."""

from __future__ import annotations

import importlib
import importlib.util
import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.pipelines.segment.region_nodes import find_avatar_regions, rig_with_avatar_regions, score_avatar_regions
from faceparts_pipeline.regions import (
    REGIONS,
    FaceLandmarker,
    face_areas,
    find_regions,
    gaussian_regions,
    region_iou,
    region_settings,
    regions_table,
    result_from_table,
    rig_with_regions,
)
from faceparts_pipeline.regions.landmarks import landmark_indices, landmark_sets

PROJECT = Path(__file__).resolve().parents[2]
REALDATA = PROJECT / ".." / "shared" / "realdata"
SCORED = ["left_brow", "right_brow", "left_eye", "right_eye", "lips", "mustache_zone", "beard_zone"]


@pytest.fixture(scope="module")
def landmarker():
    with FaceLandmarker() as model:
        yield model


@pytest.fixture(scope="module")
def demo():
    """Demo head 0 (beard and mustache), dense enough for MediaPipe to place the face's features well."""
    return synthesize_avatar("demo_00", 0, num_gaussians=20000, num_timesteps=2, seed=0)


@pytest.fixture(scope="module")
def landmark_result(demo, landmarker):
    """The demo head's regions as if its rig had none."""
    return find_regions(demo.gaussians, demo.rig, landmarker, use_rig_regions=False)


def test_landmark_sets_come_from_mediapipe():
    sets = landmark_sets()
    assert len(sets["left_eye"]) == 1 and len(sets["left_eye"][0]) == 16  # one closed contour
    assert len(sets["lips"]) == 2  # outer and inner contour
    assert len(sets["left_brow"]) == 2  # lower and upper edge
    assert set(landmark_indices("left_iris")) == {474, 475, 476, 477}


def test_landmark_regions_match_the_demo_heads_own_regions(demo, landmark_result):
    result = landmark_result
    assert result.kind == "face" and result.views[0] == "front" and len(result.views) >= 3
    assert result.landmarks.valid.mean() > 0.95  # nearly every landmark lands on the mesh
    assert set(result.origin) == {"landmarks"}
    scores = region_iou(result.labels, demo.rig.face_region_labels("skin"), face_areas(demo.rig))
    print({k: round(v, 2) for k, v in scores.items()})
    for name in SCORED:
        assert scores[name] >= 0.7, (name, scores[name])
    assert set(result.labels) <= set(REGIONS)
    # the avatar's own left is +x for the demo head
    x = demo.rig.vertices_at(0)[demo.rig.faces].mean(axis=1)[:, 0]
    assert x[result.labels == "left_eye"].mean() > 0 > x[result.labels == "right_eye"].mean()
    assert x[result.labels == "left_ear"].mean() > 0 > x[result.labels == "right_ear"].mean()


def _conf(name: str) -> dict:
    return yaml.safe_load((PROJECT / "conf" / "base" / f"parameters_{name}.yml").read_text())


@pytest.mark.parametrize("index", range(6))
def test_make_demos_heads_reach_the_bar_with_the_confs_rules(index, landmarker):
    """Issue #12's bar on `make demo`'s own six heads (their size and seed, the conf's rules): every scored landmark
    region >= 0.7 against the head's own. demo_02 (eyes set narrow) had its mustache zone's top row in the nose
    while the zone started a fixed eye distance below the nose's base (0.66)."""
    synth = _conf("synthesize")["synthesize"]
    demo = synthesize_avatar(
        f"{synth['prefix']}{index:02d}", index, num_gaussians=synth["gaussians_per_avatar"], num_timesteps=2, seed=synth["seed"]
    )
    rules = region_settings(_conf("regions")["regions"]).rules
    result = find_regions(demo.gaussians, demo.rig, landmarker, rules=rules, use_rig_regions=False)
    scores = region_iou(result.labels, demo.rig.face_region_labels("skin"), face_areas(demo.rig))
    print(index, {k: round(scores[k], 2) for k in SCORED})
    for name in SCORED:
        assert scores[name] >= 0.7, (name, scores[name])


def test_the_regions_table_round_trips_and_rejects_bad_tables(demo, landmark_result):
    table = regions_table(landmark_result)
    assert list(table.columns) == ["face", "region", "origin", "landmark_region"] and len(table) == demo.rig.num_faces
    back = result_from_table(table, "regions.parquet")
    assert np.array_equal(back.labels, landmark_result.labels) and np.array_equal(back.origin, landmark_result.origin)
    bad = table.astype({"region": object})
    bad.loc[3, "region"] = "beard"  # a part name, not a region name
    with pytest.raises(AvatarInputError, match="regions.parquet.*'region'.*'beard' at row 3"):
        result_from_table(bad, "regions.parquet")
    with pytest.raises(AvatarInputError, match="'origin'"):
        result_from_table(table.drop(columns="origin"), "regions.parquet")
    rig = rig_with_regions(demo.rig, landmark_result)
    assert set(rig.regions) <= set(REGIONS)
    assert np.array_equal(rig.face_region_labels(), landmark_result.labels)
    with pytest.raises(ValueError, match="one per rig face"):
        rig_with_regions(demo.rig, landmark_result.labels[:-1])


def test_region_iou_counts_overlap_over_union():
    found = np.array(["lips", "lips", "skin", "nose"], dtype=object)
    truth = np.array(["lips", "skin", "skin", "skin"], dtype=object)
    scores = region_iou(found, truth)
    assert scores["lips"] == pytest.approx(0.5) and scores["nose"] == 0.0 and scores["skin"] == pytest.approx(1 / 3)
    assert region_iou(found, truth, weights=np.array([3.0, 1.0, 1.0, 1.0]))["lips"] == pytest.approx(0.75)


def test_rig_regions_keep_priority_and_flame_names_are_mapped(demo, caplog):
    """A FLAME-style rig (eyeballs, a broad 'face' mask, the eyes named the wrong way round) through the node."""
    own = demo.rig.regions
    flame = {
        "face": np.arange(demo.rig.num_faces),  # too broad to name a part: left to the landmarks
        "left_eyeball": own["right_eye"],  # sides swapped on purpose: the geometry puts them right
        "right_eyeball": own["left_eye"],
        "lips": own["lips"],
        "scalp": own["scalp"],
        "teeth": own["nose"][:5],  # GaussianAvatars' teeth: unmapped, kept aside
    }
    rig = replace(demo.rig, regions=flame)
    with caplog.at_level(logging.WARNING):
        table, per_gaussian, picture = find_avatar_regions(demo.gaussians, rig, {"picture_size": 96, "image_size": 384})
    binding = demo.gaussians["binding"].to_numpy()
    same = per_gaussian["region"].astype(str).to_numpy() == result_from_table(table).labels[binding]
    assert same.mean() > 0.999  # a Gaussian takes its face's region unless it hangs far from it (at most a stray one here)
    assert "swapped" in caplog.text
    result = result_from_table(table)
    for name, faces in (("left_eye", own["left_eye"]), ("right_eye", own["right_eye"]), ("lips", own["lips"])):
        assert (result.labels[faces] == name).all() and (result.origin[faces] == "rig").all()
    assert (result.origin == "landmarks").any() and set(result.labels[result.origin == "landmarks"]) >= {"left_brow", "nose"}
    assert picture.size[0] > 4 * 96 and picture.size[1] > 2 * 96  # four views, regions + landmarks-only rows
    found = rig_with_avatar_regions(rig, table)
    assert "teeth" in found.regions and np.array_equal(found.regions["lips"], np.sort(own["lips"]))
    scores = score_avatar_regions(table, rig)
    assert set(scores["region"]) >= {"left_eye", "lips"} and scores.set_index("region").loc["left_eye", "iou"] >= 0.7


def test_bad_region_parameters_name_the_parameter(demo):
    with pytest.raises(ValueError, match=r"parameters_regions.yml: regions.rules: expected keys among .*got \['brow_width'\]"):
        find_avatar_regions(demo.gaussians, demo.rig, {"rules": {"brow_width": 1.0}})
    with pytest.raises(ValueError, match=r"parameters_regions.yml: regions.rig_region_map: expected .*got \{'scalp': 'hair'\}"):
        find_avatar_regions(demo.gaussians, demo.rig, {"rig_region_map": {"scalp": "hair"}})


def test_a_plain_capture_gets_a_region_per_gaussian(landmarker):
    avatar = synthesize_avatar("plain_01", 1, num_gaussians=12000, num_timesteps=1, seed=0)
    placed = globalize(avatar.gaussians, avatar.rig, 0)
    plain = gt.make_table(
        {c: placed[c].to_numpy() for c in gt.table_columns(3, False)}, avatar_id="plain_01", sh_degree=3, frame="global"
    )
    plain[gt.POSITION] = (plain[gt.POSITION].to_numpy() * 100.0 + [0.0, 160.0, 0.0]).astype(np.float32)  # cm, 1.6 m up
    plain[gt.SCALE] = (plain[gt.SCALE].to_numpy() + np.log(100.0)).astype(np.float32)
    result = find_regions(plain, None, landmarker)
    assert result.kind == "gaussian" and len(result.labels) == len(plain)
    assert np.array_equal(gaussian_regions(plain, result), result.labels)
    part = avatar.ground_truth["part"].astype(str).to_numpy()
    for truth, region in (("left_eye", "left_eye"), ("right_eye", "right_eye"), ("lips", "lips"), ("clothing", "clothing")):
        recall = (result.labels[part == truth] == region).mean()  # MediaPipe's eye almond is tighter than the demo's disc
        precision = (part[result.labels == region] == truth).mean()
        print(truth, round(recall, 2), round(precision, 2))
        assert recall > 0.4 and precision > 0.6, (truth, recall, precision)  # the rest: the lids round the eye
    x = plain["x"].to_numpy()
    assert x[result.labels == "left_eye"].mean() > x[result.labels == "right_eye"].mean()
    table = regions_table(result)
    assert list(table.columns)[0] == "gaussian" and isinstance(table["region"].dtype, pd.CategoricalDtype)


def _lam_head(name: str):
    if importlib.util.find_spec("faceparts_pipeline.lam") is None or not hasattr(
        importlib.import_module("faceparts_pipeline.lam"), "read_lam"
    ):
        reason = "faceparts_pipeline.lam.read_lam is not there yet: no real heads to find regions on"
        print(reason)
        pytest.skip(reason)
    path = REALDATA / f"lam_{name}.zip"
    if not path.exists():
        reason = f"real LAM data not available: {path} is absent (it ships beside the project, not in it)"
        print(reason)
        pytest.skip(reason)
    from faceparts_pipeline.lam import read_lam  # noqa: PLC0415

    return read_lam(path, timesteps=1)


@pytest.mark.parametrize("name", ["nyx", "p2-1"])
def test_regions_on_the_real_lam_heads(name, landmarker):
    table, rig = _lam_head(name)
    result = find_regions(table, rig, landmarker)
    assert len(result.views) >= 3
    counts = {n: int((result.labels == n).sum()) for n in REGIONS}
    print(name, counts)
    for region in ("left_eye", "right_eye", "left_brow", "right_brow", "lips", "nose", "scalp", "neck"):
        assert counts[region] > 20, (region, counts[region])
    centres = rig.vertices_at(rig.neutral_timestep)[rig.faces].mean(axis=1)
    left, right = (centres[result.labels == f"{s}_eye"] for s in ("left", "right"))
    assert left[:, 0].mean() > right[:, 0].mean()  # the avatar's own left is +x
    assert centres[result.labels == "left_brow"][:, 1].mean() > left[:, 1].mean()  # brows above the eyes
    height = {n: centres[result.labels == n][:, 1].mean() for n in ("lips", "mustache_zone", "nose")}
    assert height["lips"] < height["mustache_zone"] < height["nose"]  # the mustache zone between nose and upper lip
    assert result.detached is not None and len(result.detached) == len(table)
