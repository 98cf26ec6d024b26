"""A tiny sweep (2 k x 2 eps) through a real KedroSession; MLflow holds parent and children."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
from PIL import Image

from tests.pipelines.conftest import latest_run, tracking_client


def test_sweep_logs_one_parent_and_a_child_per_cell(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("sweep")
    client = tracking_client()
    parent = latest_run(client, "sweep")
    experiment = client.get_experiment_by_name("faceparts_pipeline")
    children = client.search_runs([experiment.experiment_id], filter_string=f"tags.mlflow.parentRunId = '{parent.info.run_id}'")
    assert len(children) == 4
    cells = {(c.data.params["k"], c.data.params["variant"], c.data.params["eps"], c.data.params["split"]) for c in children}
    assert cells == {(k, *v) for k in ("2", "3") for v in (("surface_split", "auto", "True"), ("paper", "0.006", "False"))}
    assert {c.data.params["method"] for c in children} == {"surface", "dbscan"}
    for child in children:
        assert child.data.params["avatar"] == "tiny_00" and child.data.params["min_samples"] == "5"
        assert {
            "num_segments",
            "noise_fraction",
            "ari_segments",
            "final_loss",
            "best_iou_hair",
            "channel_usage_0",
            "channel_usage_1",
        } <= set(child.data.metrics)
    summary_dir = project / "data" / "08_reporting" / "sweep"
    versions = sorted((summary_dir / "summary.parquet").iterdir())
    summary = pd.read_parquet(versions[-1] / "summary.parquet")
    assert len(summary) == 4 and set(summary["k"]) == {2, 3}
    paper = summary[summary["variant"] == "paper"]
    assert (paper["dropped_fraction"] == paper["noise_fraction"]).all()  # the paper drops its noise ...
    assert (summary.loc[summary["variant"] == "surface_split", "dropped_fraction"] == 0).all()  # ... attach keeps all
    for picture in ("metrics_vs_k.png", "metrics_vs_eps.png", "metrics_by_variant.png"):
        assert (summary_dir / picture).exists()
    table = (summary_dir / "best_by_variant.md").read_text().splitlines()
    assert table[0].startswith("| avatar | variant | k |") and len(table) == 4  # header, rule, one row per variant
    assert {line.split(" | ")[1] for line in table[2:]} == {"surface_split", "paper"}
    with Image.open(project / "data" / "08_reporting" / "tiny_00" / "sweep_segments_by_k.png") as sheet:
        assert sheet.width > 2 * 48 and sheet.height > 2 * 48  # channels and segments for k = 2, 3
    artifacts = {a.path for a in client.list_artifacts(parent.info.run_id)}
    assert {"metrics_vs_k.png", "metrics_vs_eps.png", "metrics_by_variant.png", "best_by_variant.md", "summary.csv"} <= artifacts


def test_kedro_viz_build_runs_offline_and_lists_the_segment_nodes(project):
    result = subprocess.run(
        [sys.executable, "-m", "kedro", "viz", "build"],
        cwd=project,
        capture_output=True,
        check=False,  # the assertion below shows stderr
        text=True,
        timeout=300,
        env={"PATH": "/usr/bin:/bin", "KEDRO_DISABLE_TELEMETRY": "true", "HOME": str(project)},
    )
    assert result.returncode == 0, result.stderr[-2000:]
    main = json.loads((project / "build" / "api" / "main").read_text())
    names = {n["name"] for n in main["nodes"] if n.get("type") == "task"}
    assert {"globalize", "build_features", "train_disentangler", "label", "dbscan", "catalog_segments", "score"} <= names
    assert {"segment", "sweep", "swap"} <= {p["id"] for p in main["pipelines"]}
