"""Through the real pipelines on small demo heads: a mustache that droops out of its zone is one named segment, a
clean-shaven head has no facial hair named, and a grey beard, lighter than the skin, is named beard (issue 25)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import yaml

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset

SMALL = {"count": 2, "prefix": "small_", "gaussians_per_avatar": 12000, "timesteps": 2, "seed": 11}
DROOPING, SHAVED = "small_01__horseshoe_mustache", "small_00__clean_shaven"  # small_01 has no hair of its own
GREY = "small_01__full_beard_grey"  # lighter than the skin: named by its look, not by being darker


def _parquet(folder):
    return pd.read_parquet(next(folder.iterdir()) if folder.is_dir() else folder)


def test_a_drooping_mustache_is_one_named_segment_and_a_shaved_chin_names_no_facial_hair(project, run_pipeline):
    local = project / "conf" / "local"
    (local / "parameters_synthesize.yml").write_text(yaml.safe_dump({"synthesize": SMALL}))
    segment = yaml.safe_load((local / "parameters_segment.yml").read_text())
    segment["segment"]["training"]["epochs"] = 20  # the tiny suite's 4 epochs leave a dark mustache in the skin's channel
    (local / "parameters_segment.yml").write_text(yaml.safe_dump(segment))
    variants = ["horseshoe_mustache", "clean_shaven", "full_beard/grey"]
    bed = {"heads": None, "seed": 5, "variants": variants, "sheet": {"image_size": 48}}
    (local / "parameters_testbed.yml").write_text(yaml.safe_dump({"testbed": bed}))
    run_pipeline("synthesize")
    run_pipeline("testbed")
    (local / "parameters.yml").write_text(yaml.safe_dump({"avatars": [DROOPING, SHAVED, GREY]}))
    run_pipeline("segment")

    raw, out, report = (project / "data" / d for d in ("01_raw/avatars", "07_model_output", "08_reporting"))
    truth = pd.read_parquet(raw / DROOPING / "ground_truth.parquet")["part"].to_numpy()
    zone = pd.read_parquet(project / "data" / "03_primary" / DROOPING / "gaussian_regions.parquet")["region"].astype(str)
    segments = _parquet(out / DROOPING / "segments.parquet")
    members = _parquet(out / DROOPING / "segment_gaussians.parquet")
    assert (segments["name"] == "mustache").sum() == 1, segments.groupby("name")["count"].sum().to_dict()
    (mustache_id,) = segments.loc[segments["name"] == "mustache", "segment_id"]
    clusters = _parquet(out / DROOPING / "clusters.parquet")
    keys = np.array([f"c{c}_s{k}" for c, k in zip(clusters["channel"], clusters["cluster"], strict=True)])
    named = keys == mustache_id
    assert named.sum() == (members["segment_id"] == mustache_id).sum()
    droop = (truth == "mustache") & (zone.to_numpy() != "mustache_zone")
    assert droop.sum() >= 10  # the style runs out of its zone past the mouth corners
    # measured 7 of its 13 tails (a zone cut takes none; the tails seed a "beard" of their own below the corners)
    assert named[droop].mean() >= 0.5, f"the mustache holds {named[droop].mean():.2f} of its tails outside the zone"
    scores = json.loads((report / DROOPING / "segmentation_scores.json").read_text())
    assert scores["named_iou"]["mustache"] >= 0.6, scores["named_iou"]  # 0.74 measured (12k Gaussians, 20 epochs)

    shaved = json.loads((report / SHAVED / "segmentation_scores.json").read_text())
    head = len(pd.read_parquet(raw / SHAVED / "ground_truth.parquet"))
    wrong = shaved["named_without_truth"]["beard"] + shaved["named_without_truth"]["mustache"]
    assert wrong <= 0.01 * head, shaved["named_without_truth"]

    truth = pd.read_parquet(raw / GREY / "ground_truth.parquet")["part"].to_numpy()
    luminance = gt.rgb_from_dc(AvatarPLYDataset(filepath=str(raw / GREY / "point_cloud.ply")).load()[gt.F_DC].to_numpy()).mean(1)
    assert np.median(luminance[truth == "beard"]) > np.median(luminance[truth == "skin"])  # not darker: lighter
    grey = json.loads((report / GREY / "segmentation_scores.json").read_text())
    assert grey["named_iou"]["beard"] >= 0.8, grey["named_iou"]  # 0.94 measured (the darker rule took a quarter of it)
