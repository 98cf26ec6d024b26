"""``kedro run --pipelines=segment`` on two tiny demo avatars through a real KedroSession."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, TorchModelDataset
from faceparts_pipeline.regions.vocabulary import REGION_ORDER
from faceparts_pipeline.segment.catalog import SEGMENT_COLUMNS
from faceparts_pipeline.segment.checkpoint import relabel
from tests.pipelines.conftest import latest_run, tracking_client

AVATARS = ("tiny_00", "tiny_01")
AVATAR_REGIONS = [*REGION_ORDER, "unassigned"]


def _latest(folder):
    versions = sorted(p for p in folder.iterdir())
    return versions[-1] / folder.name


def test_segment_writes_catalog_scores_and_mlflow_run(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    for avatar in AVATARS:
        out = project / "data" / "07_model_output" / avatar
        segments = pd.read_parquet(_latest(out / "segments.parquet"))
        assert list(segments.columns) == SEGMENT_COLUMNS and len(segments) >= 2
        assert segments["segment_id"].is_unique and (segments["count"] > 0).all()
        assert set(json.loads(segments["regions"].iloc[0])) <= set(AVATAR_REGIONS)
        members = pd.read_parquet(_latest(out / "segment_gaussians.parquet"))
        assert set(members["segment_id"]) == set(segments["segment_id"])
        assert members.groupby("segment_id").size().to_dict() == segments.set_index("segment_id")["count"].to_dict()
        assert gt.BINDING in members.columns and members[gt.BINDING].dtype == np.int32  # local, still bound
        plys = sorted((out / "segments").glob("*.ply"))
        assert len(plys) == len(segments)
        one = AvatarPLYDataset(filepath=str(plys[0])).load()
        assert gt.BINDING not in one.columns  # standard 3DGS, global
        scores = json.loads((project / "data" / "08_reporting" / avatar / "segmentation_scores.json").read_text())
        assert {"ari_channels", "ari_segments", "best_iou"} <= set(scores)
        assert -1 <= scores["ari_channels"] <= 1 and all(0 <= v <= 1 for v in scores["best_iou"].values())
        assert (project / "data" / "08_reporting" / avatar / "segments.png").stat().st_size > 1000
        # the versioned model relabels the avatar exactly as the run did
        model_dir = project / "data" / "06_models" / avatar / "disentangler.pt"
        checkpoint = TorchModelDataset(filepath=str(_latest(model_dir))).load()
        features = pd.read_parquet(project / "data" / "04_feature" / avatar / "features.parquet")
        channels = pd.read_parquet(_latest(out / "channels.parquet"))["channel"].to_numpy()
        np.testing.assert_array_equal(relabel(checkpoint, features[["u", "v", "w"]].to_numpy(np.float32)), channels)

    client = tracking_client()
    run = latest_run(client, "segment")  # one run for the whole segment pipeline
    assert {"k", "eps", "min_samples", "tau_start", "tau_end", "epochs", "lr"} <= set(run.data.params)
    assert run.data.params["k"] == "3"
    # the nodes' parameters under their dotted paths, sent in batches by the project's kedro-mlflow hook, into the
    # same run (the plugin's own hook, were it registered beside it, would have opened a nested run for the flat ones)
    assert run.data.params["segment.model.k"] == "3" and run.data.params["render.image_size"] == "48"
    assert not client.search_runs([run.info.experiment_id], f"tags.mlflow.parentRunId = '{run.info.run_id}'")
    metrics = run.data.metrics
    for avatar in AVATARS:
        for name in ("loss", "num_segments", "noise_fraction", "ari_channels", "ari_segments", "best_iou_hair"):
            assert f"{avatar}.{name}" in metrics, name
        history = client.get_metric_history(run.info.run_id, f"{avatar}.loss")
        assert len(history) == 4  # one point per epoch
    artifacts = {a.path for a in client.list_artifacts(run.info.run_id, AVATARS[0])}
    assert f"{AVATARS[0]}/segments.png" in artifacts


def test_same_seed_same_labels(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    folder = project / "data" / "07_model_output" / "tiny_00" / "channels.parquet"
    first = pd.read_parquet(_latest(folder))["channel"].to_numpy()
    run_pipeline("segment")
    assert len(list(folder.iterdir())) == 2  # versioned: the earlier result is kept
    np.testing.assert_array_equal(pd.read_parquet(_latest(folder))["channel"].to_numpy(), first)
