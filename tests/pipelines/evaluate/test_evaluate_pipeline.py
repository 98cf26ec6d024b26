"""``kedro run --pipelines=evaluate`` on two tiny demo avatars, with the real offline face models."""

from __future__ import annotations

import json

import pytest
from kedro.io.core import Version
from kedro_datasets.pandas import ParquetDataset
from PIL import Image

from tests.pipelines.conftest import latest_run, tracking_client

QUICK_TINY = {"profile": "quick", "image_size": 128, "timesteps": 2, "views": {"front": [0.0, 0.0]}}


def test_evaluate_writes_table1_and_brackets_transfers_between_control_and_reference(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    run_pipeline("evaluate", evaluate=QUICK_TINY)  # as --params nests them: the rest comes from the code's defaults
    report = project / "data" / "08_reporting" / "evaluation"
    markdown = (report / "table1.md").read_text()
    assert "SFace" in markdown and "MediaPipe" in markdown and "Inception" in markdown  # models named
    plan = json.loads((report / "plan.json").read_text())
    transfers = [p for p in plan if p["kind"] == "transfer"]
    assert transfers and all(p["source"] != p["target"] for p in transfers)
    table = ParquetDataset(filepath=str(report / "table1.parquet"), version=Version(None, None)).load().set_index("segment")
    control, reference, overall = table.loc["control: same avatar"], table.loc["reference: other avatar"], table.loc["Global Avg"]
    assert control["id_mean"] == pytest.approx(1.0, abs=1e-12)  # identical renders (cosine up to float rounding)
    assert control["aed_mean"] == 0.0 and control["apd_mean"] == 0.0
    assert control["fid"] == pytest.approx(0.0, abs=1e-9)
    assert reference["id_mean"] < overall["id_mean"] < 1.0  # a transplanted part changes identity less than a new face
    assert overall["pairs"] == len(transfers) and overall["frames"] == 2 * len(transfers)
    assert table["id_model"].str.contains("SFace").all()
    frames = ParquetDataset(
        filepath=str(project / "data" / "07_model_output" / "evaluation" / "frame_scores.parquet"), version=Version(None, None)
    ).load()
    assert len(frames) == 2 * len(plan) and set(frames["kind"]) == {"transfer", "control", "reference"}
    missed = int(frames["id"].isna().sum())
    assert missed == int((~frames["face_found_original"] | ~frames["face_found_edited"]).sum())  # counted, not filled
    assert markdown.count("| control: same avatar | 0.000 (0.000) | 0.000 (0.000) | 1.000 (0.000) | 0.000") == 1
    renders = project / "data" / "07_model_output" / "evaluation" / "renders"
    originals = [p for p in renders.rglob("*.png") if p.parent.parent.name == "original"]  # renders/<target>/original/<avatar>
    assert len(originals) == 2 * 2  # each original once: 2 avatars x 2 frames
    client = tracking_client()
    run = latest_run(client, "evaluate")
    assert run.data.metrics["evaluate.control.id_mean"] == pytest.approx(1.0, abs=1e-12)
    assert run.data.metrics["evaluate.global_avg.id_mean"] == overall["id_mean"]
    artifacts = [a.path for a in client.list_artifacts(run.info.run_id, "evaluation")]
    assert {"evaluation/table1.md", "evaluation/originals_and_edits.png", "evaluation/models.json"} <= set(artifacts)
    with Image.open(report / "originals_and_edits.png") as sheet:
        assert sheet.width > 2 * 128  # original and edited side by side


def test_an_unknown_profile_is_a_clear_error(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    try:
        run_pipeline("evaluate", evaluate={"profile": "fast"})
    except Exception as exc:
        assert "profile" in str(exc) and "paper" in str(exc) and "quick" in str(exc)
    else:
        raise AssertionError("an unknown profile must not run")
    assert not (project / "data" / "08_reporting" / "evaluation" / "table1.md").exists()
