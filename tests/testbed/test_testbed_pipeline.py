"""The ``testbed`` pipeline on the tiny demo heads: every changed Gaussian labelled once, reproducible from the seed,
and each variant an avatar the segment pipeline reads as any other."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from PIL import Image

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset
from faceparts_pipeline.testbed import STYLES

HEADS = ("tiny_00", "tiny_01")  # tiny_00 has a beard and a mustache, tiny_01 none
COMBINED = "goatee_long+horseshoe_mustache+thick_brows"
VARIANTS = ["full_beard", "goatee_long/red", "horseshoe_mustache", "thick_brows", "bald", "clean_shaven", COMBINED]
NAMES = ["full_beard", "goatee_long_red", "horseshoe_mustache", "thick_brows", "bald", "clean_shaven", COMBINED.replace("+", "-")]


def _configure(project: Path, seed: int, avatars: list[str] | None = None) -> None:
    bed = {"heads": None, "seed": seed, "variants": VARIANTS, "sheet": {"image_size": 48, "distance": 2.0}}
    (project / "conf" / "local" / "parameters_testbed.yml").write_text(yaml.safe_dump({"testbed": bed}))
    if avatars is not None:
        (project / "conf" / "local" / "parameters.yml").write_text(yaml.safe_dump({"avatars": avatars}))


def _avatar(project: Path, name: str) -> Path:
    return project / "data" / "01_raw" / "avatars" / name


def _table(folder: Path) -> pd.DataFrame:
    return AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).load()


def _changed_rows(base: pd.DataFrame, variant: pd.DataFrame) -> np.ndarray:
    columns = gt.float_columns(gt.sh_degree_of(base))
    return np.flatnonzero((base[columns].to_numpy() != variant[columns].to_numpy()).any(axis=1))


def test_testbed_labels_every_changed_gaussian_once_and_reproduces_from_its_seed(project, run_pipeline):
    _configure(project, seed=3)
    run_pipeline("synthesize")
    run_pipeline("testbed")
    summary = json.loads((project / "data" / "08_reporting" / "testbed" / "catalogue.json").read_text())
    assert summary["seed"] == 3 and set(summary["heads"]) == set(HEADS)
    assert set(summary["variants"]) == {f"{h}__{n}" for h in HEADS for n in NAMES}
    sheet = Image.open(project / "data" / "08_reporting" / "testbed" / "catalogue.png")
    assert sheet.height > 48 * (len(VARIANTS) + 1) and sheet.width > 48 * 2 * len(HEADS)

    for head in HEADS:
        base = _table(_avatar(project, head))
        base_truth = pd.read_parquet(_avatar(project, head) / "ground_truth.parquet")
        for name in NAMES:
            folder = _avatar(project, f"{head}__{name}")
            assert {p.name for p in folder.iterdir()} >= {"point_cloud.ply", "rig.npz", "ground_truth.parquet"}
            variant, truth = _table(folder), pd.read_parquet(folder / "ground_truth.parquet")
            # one label per Gaussian, in the avatar's row order
            assert truth["gaussian"].tolist() == list(range(len(base))) and len(variant) == len(base)
            assert (variant[gt.BINDING].to_numpy() == base[gt.BINDING].to_numpy()).all()
            changed = _changed_rows(base, variant)
            card = summary["variants"][f"{head}__{name}"]
            parts = {part for name_ in card["style"].split("+") for part in STYLES[name_].parts}
            # every Gaussian that changed is counted once under the label it now has, and only those changed
            assert card["changed"] == len(changed) == sum(card["labelled"].values()), (head, name)
            now = truth["part"].to_numpy()
            assert pd.Series(now[changed]).value_counts().to_dict() == card["labelled"], (head, name)
            assert set(now[changed]) <= {*parts, "skin"}, (head, name)
            unchanged = np.setdiff1d(np.arange(len(base)), changed)
            assert (now[unchanged] == base_truth["part"].to_numpy()[unchanged]).all(), (head, name)

        grown = {n: pd.read_parquet(_avatar(project, f"{head}__{n}") / "ground_truth.parquet")["part"] for n in NAMES}
        assert (grown["full_beard"] == "beard").sum() > 40 and (grown["full_beard"] == "mustache").sum() >= 3
        assert (grown["horseshoe_mustache"] == "mustache").sum() >= 3  # a tiny head has few Gaussians over the lip
        assert (grown["thick_brows"] == "left_eyebrow").sum() > 10 and (grown["thick_brows"] == "right_eyebrow").sum() > 10
        assert {"beard", "mustache", "left_eyebrow", "right_eyebrow"} <= set(
            summary["variants"][f"{head}__{NAMES[-1]}"]["labelled"]
        )
        assert "hair" not in set(grown["bald"])
        assert not {"beard", "mustache"} & set(grown["clean_shaven"])
    assert summary["variants"]["tiny_00__clean_shaven"]["labelled"].get("skin", 0) > 0  # tiny_00's own beard, shaved
    assert summary["variants"]["tiny_01__clean_shaven"]["changed"] == 0  # nothing to shave

    # the same seed writes the same files; another seed other ones
    kept = {n: (_avatar(project, f"tiny_00__{n}") / "point_cloud.ply").read_bytes() for n in NAMES}
    truths = {n: (_avatar(project, f"tiny_00__{n}") / "ground_truth.parquet").read_bytes() for n in NAMES}
    run_pipeline("testbed")
    for n in NAMES:
        assert (_avatar(project, f"tiny_00__{n}") / "point_cloud.ply").read_bytes() == kept[n], n
        assert (_avatar(project, f"tiny_00__{n}") / "ground_truth.parquet").read_bytes() == truths[n], n
    _configure(project, seed=4)
    run_pipeline("testbed")
    assert (_avatar(project, "tiny_00__full_beard") / "point_cloud.ply").read_bytes() != kept["full_beard"]
    assert (_avatar(project, "tiny_00__bald") / "point_cloud.ply").read_bytes() == kept["bald"]  # bald draws no noise

    # a variant is an avatar like any other: the segment pipeline reads and scores it
    shutil.rmtree(project / "data" / "08_reporting" / "testbed")
    _configure(project, seed=4, avatars=["tiny_00__horseshoe_mustache"])
    run_pipeline("segment")
    scores = json.loads(
        (project / "data" / "08_reporting" / "tiny_00__horseshoe_mustache" / "segmentation_scores.json").read_text()
    )
    assert "mustache" in json.dumps(scores)
