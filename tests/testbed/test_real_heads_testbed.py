"""The test bed on a real LAM head of ../shared/realdata: styles that leave their landmark zones do, with truth.

The archive is linked into the throwaway project as ``make realdata`` links it, with its hand-made ground truth.
Skipped, with the reason, where ../shared is absent.
"""

from __future__ import annotations

import json
import shutil

import pandas as pd
import pytest
import yaml

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.framing import head_frame
from tests.pipelines.conftest import PROJECT_ROOT

REALDATA = PROJECT_ROOT.parent / "shared" / "realdata"
HEAD = "lam_p2-1"  # a young man with a thin goatee and mustache of his own
VARIANTS = ["goatee_long", "horseshoe_mustache", "bald", "clean_shaven"]


@pytest.fixture
def real_head(project):
    if not (REALDATA / f"{HEAD}.zip").exists():
        pytest.skip(f"real LAM heads not available: {REALDATA} holds no {HEAD}.zip (they ship beside the project)")
    raw = project / "data" / "01_raw" / "avatars" / HEAD
    raw.mkdir(parents=True)
    (raw / f"{HEAD}.zip").symlink_to(REALDATA / f"{HEAD}.zip")
    (raw / "arkit_clip.json").symlink_to(REALDATA / "arkit_clip.json")
    shutil.copy(PROJECT_ROOT / "ground_truth" / "real_heads" / f"{HEAD}.parquet", raw / "ground_truth.parquet")
    local = project / "conf" / "local"
    (local / "globals.yml").write_text(yaml.safe_dump({"lam": {"clip": None, "timesteps": 2}}))
    bed = {"heads": [HEAD], "seed": 25, "variants": VARIANTS, "sheet": {"image_size": 64}}
    (local / "parameters_testbed.yml").write_text(yaml.safe_dump({"testbed": bed}))
    return project


def _placed(project, name: str) -> tuple[pd.DataFrame, pd.Series, object]:
    folder = project / "data" / "01_raw" / "avatars" / name
    rig = RigDataset(filepath=str(folder / "rig.npz")).load()
    table = globalize(AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).load(), rig, rig.neutral_timestep)
    return table, pd.read_parquet(folder / "ground_truth.parquet")["part"], rig


def test_a_long_goatee_runs_down_the_throat_and_a_horseshoe_droops_past_the_mouth(real_head, run_pipeline):
    project = real_head
    run_pipeline("testbed")
    summary = json.loads((project / "data" / "08_reporting" / "testbed" / "catalogue.json").read_text())
    landmarks = pd.read_parquet(project / "data" / "02_intermediate" / HEAD / "face_landmarks.parquet")
    height = landmarks.sort_values("landmark")["y"].to_numpy()  # LAM heads are y-up
    goatee, truth, rig = _placed(project, f"{HEAD}__goatee_long")
    size = head_frame(rig).size
    y = goatee[gt.POSITION[1]].to_numpy()
    beard = truth.to_numpy() == "beard"
    assert beard.sum() > 150, summary["variants"][f"{HEAD}__goatee_long"]
    assert (y[beard] < height[152] - 0.06 * size).sum() > 10  # well below the chin, on the throat

    horseshoe, truth, _ = _placed(project, f"{HEAD}__horseshoe_mustache")
    y = horseshoe[gt.POSITION[1]].to_numpy()
    mustache = truth.to_numpy() == "mustache"
    assert mustache.sum() > 100
    corners = min(height[61], height[291])
    assert (y[mustache] < corners - 0.04 * size).sum() >= 8  # its bars hang a centimetre and more past the mouth corners

    parts = summary["heads"][HEAD]["parts"]
    for name, gone in (("bald", {"hair"}), ("clean_shaven", {"beard", "mustache"})):
        _, truth, _ = _placed(project, f"{HEAD}__{name}")
        assert not gone & set(truth), name
        labelled = summary["variants"][f"{HEAD}__{name}"]["labelled"]
        assert set(labelled) == {"skin"} and labelled["skin"] >= sum(parts.get(p, 0) for p in gone), (name, labelled)
