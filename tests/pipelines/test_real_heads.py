"""The two real LAM heads of ../shared/realdata through segment, swap and evaluate (tiny settings).

The archives are not the project's: they are linked into the throwaway project as ``make realdata``
links them, with their hand-made ground truth. Skipped, with the reason, where ../shared is absent.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest
import yaml
from PIL import Image
from scipy.spatial import cKDTree

from faceparts_pipeline.formats.gaussian_ply import read_gaussian_ply
from faceparts_pipeline.formats.rig_npz import read_rig_npz
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from tests.pipelines.conftest import PROJECT_ROOT

REALDATA = PROJECT_ROOT.parent / "shared" / "realdata"
HEADS = ("lam_nyx", "lam_p2-1")
GROUND_TRUTH = PROJECT_ROOT / "ground_truth" / "real_heads"


def _shows_a_head(path, min_share: float = 0.05) -> float:
    """Share of the picture's pixels that are not the white background (a blank frame has none)."""
    pixels = np.asarray(Image.open(path).convert("RGB")).astype(np.int16)
    share = float((pixels < 235).any(axis=-1).mean())
    assert share > min_share, f"{path}: {share:.3f} of the pixels differ from the background"
    return share


@pytest.fixture
def real_heads(project):
    if not all((REALDATA / f"{h}.zip").exists() for h in HEADS):
        pytest.skip(
            f"real LAM heads not available: {REALDATA} holds no lam_nyx.zip / lam_p2-1.zip (they ship beside the project)"
        )
    raw = project / "data" / "01_raw" / "avatars"
    for head in HEADS:
        (raw / head).mkdir(parents=True)
        (raw / head / f"{head}.zip").symlink_to(REALDATA / f"{head}.zip")
        (raw / head / "arkit_clip.json").symlink_to(REALDATA / "arkit_clip.json")
        shutil.copy(GROUND_TRUTH / f"{head}.parquet", raw / head / "ground_truth.parquet")
    local = project / "conf" / "local"
    (local / "parameters.yml").write_text(yaml.safe_dump({"avatars": list(HEADS)}))
    (local / "globals.yml").write_text(yaml.safe_dump({"lam": {"clip": None, "timesteps": 6}}))
    (local / "parameters_regions.yml").write_text(yaml.safe_dump({"regions": {"image_size": 384, "picture_size": 96}}))
    return project


def test_real_heads_are_segmented_named_transplanted_and_evaluated(real_heads, run_pipeline):
    project = real_heads
    run_pipeline("segment")
    report = project / "data" / "08_reporting"
    names = {}
    for head in HEADS:
        segments = pd.read_parquet(next((project / "data" / "07_model_output" / head / "segments.parquet").iterdir()))
        names[head] = set(segments["name"])
        assert {"left_eye", "right_eye", "lips"} <= names[head], (head, names[head])  # named from the face's regions
        assert "skin" in names[head] and "hair" in names[head]
        scores = json.loads((report / head / "segmentation_scores.json").read_text())
        assert {"hair", "left_eye", "right_eye", "lips"} <= set(scores["best_iou"])  # scored against the ground truth
        for picture in ("segments.png", "regions.png"):
            _shows_a_head(report / head / picture)
    source, target = "lam_p2-1", "lam_nyx"
    run_pipeline("swap", swap={"source": source, "segments": ["hair"], "target": target, "hair_transplant": True})
    (transfer,) = [p for p in (report / "swaps").iterdir() if p.name.startswith(f"{source}__hair__")]
    (run,) = list(transfer.iterdir())
    _shows_a_head(run / "before_after.png")
    check = json.loads((run / "ground_truth_check.json").read_text())
    assert check["transferred"] > 500 and check["expected_regions"] == ["scalp"]
    assert check["landing_fraction"] > 0.3  # LAM hangs much of the hair off faces round the scalp (measured 0.43)
    # nyx came from a LAM archive: the edited head is written back as one, and reads back (at the neutral
    # timestep: a hair transplant reshapes the rest mesh, which LAM's morph targets then move on their own)
    models = project / "data" / "07_model_output" / "swaps" / transfer.name
    (archive,) = (models / "lam.zip").glob("*/lam.zip")
    (merged_ply,) = (models / "point_cloud.ply").glob("*/point_cloud.ply")
    (rig_file,) = (models / "rig.npz").glob("*/rig.npz")
    back, back_rig = read_lam(archive, timesteps=2)
    merged, rig = read_gaussian_ply(merged_ply.read_bytes(), merged_ply), read_rig_npz(rig_file.read_bytes(), rig_file)
    assert len(back) == len(merged)
    ours, theirs = (globalize(t, r, 0)[["x", "y", "z"]].to_numpy() for t, r in ((merged, rig), (back, back_rig)))
    assert cKDTree(theirs).query(ours)[0].max() < 1e-5
    run_pipeline("evaluate", evaluate={"image_size": 224, "timesteps": 2, "views": {"front": [0.0, 0.0], "left": [30.0, 0.0]}})
    frames = pd.read_parquet(next((project / "data" / "07_model_output" / "evaluation" / "frame_scores.parquet").iterdir()))
    assert len(frames) and {"eyes"} <= set(frames["class"])
    missed = (~frames["face_found_original"] | ~frames["face_found_edited"]).mean()
    assert missed < 0.1, f"{missed:.0%} of the evaluation frames had no face"
    renders = list((project / "data" / "07_model_output" / "evaluation" / "renders").rglob("*.png"))
    assert renders and all(_shows_a_head(p, 0.2) for p in renders[:6])


# measured with the conf's defaults (README, Segmentation): what the real heads reach and must keep reaching
BAR = 0.7
REACHED = {
    "lam_nyx": ("hair", "left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips"),
    "lam_p2-1": ("hair", "left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips"),
}


def test_real_heads_segment_with_the_confs_defaults_reach_the_bar(real_heads, run_pipeline):
    """The segment pipeline with conf/base's segment and regions parameters as they are (not the tiny ones), scored
    against the hand-made ground truth: the parts the defaults isolate stay >= 0.7 best-match IoU. (p2-1's goatee,
    0.30, does not reach it yet: README, Real heads.)"""
    project = real_heads
    local = project / "conf" / "local"
    (local / "parameters_segment.yml").unlink()  # conf/base's segment block, whole
    regions = yaml.safe_load((project / "conf" / "base" / "parameters_regions.yml").read_text())["regions"]
    (local / "parameters_regions.yml").write_text(yaml.safe_dump({"regions": {**regions, "picture_size": 96}}))
    run_pipeline("segment")
    for head, parts in REACHED.items():
        scores = json.loads((project / "data" / "08_reporting" / head / "segmentation_scores.json").read_text())
        short = {p: round(scores["best_iou"][p], 3) for p in parts if scores["best_iou"][p] < BAR}
        assert not short, f"{head}: below {BAR}: {short} (all: {scores['best_iou']})"
    # by name, what `swap --segments beard` takes (issue 25): p2-1's goatee at least its best match before the parts
    # grew (0.30; 0.37 measured, his ink jaw lines left out of the beard), and nyx, who has none, at most 1% of her
    # Gaussians named beard or mustache
    report = project / "data" / "08_reporting"
    p21 = json.loads((report / "lam_p2-1" / "segmentation_scores.json").read_text())
    assert p21["named_iou"]["beard"] >= 0.30, p21["named_iou"]
    nyx = json.loads((report / "lam_nyx" / "segmentation_scores.json").read_text())
    wrong = sum(nyx["named_without_truth"].get(p, 0) for p in ("beard", "mustache"))
    assert wrong <= 0.01 * len(pd.read_parquet(GROUND_TRUTH / "lam_nyx.parquet")), nyx["named_without_truth"]
