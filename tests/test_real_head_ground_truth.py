"""The hand-made ground truth of the two real LAM heads (``ground_truth/real_heads``): complete, in the demo's
vocabulary, plausible in counts and geometry, and reproduced exactly by its script."""

from __future__ import annotations

import functools
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from faceparts_pipeline.render.splats import Splats

ROOT = Path(__file__).resolve().parents[1]
GROUND_TRUTH = ROOT / "ground_truth" / "real_heads"
REALDATA = ROOT.parent / "shared" / "realdata"
ARCHIVES = {"lam_nyx": "lam_nyx.zip", "lam_p2-1": "lam_p2-1.zip"}
DOCUMENTED_COUNT = 20_018  # Gaussians per head (one per skin.glb vertex), see ground_truth/real_heads/README.md
PARTS = {"skin", "hair", "clothing", "left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips", "beard", "mustache"}
# plausible ranges per part: an eye is its eyeball (2,178 vertices, partly seen as skin through the lids) plus the lid line
PLAUSIBLE = {
    "lam_nyx": {
        "skin": (6000, 12000),
        "hair": (1500, 5000),
        "clothing": (2500, 6000),
        "left_eye": (1500, 3000),
        "right_eye": (1500, 3000),
        "left_eyebrow": (20, 200),
        "right_eyebrow": (20, 200),
        "lips": (300, 1200),
    },
    "lam_p2-1": {
        "skin": (7000, 13000),
        "hair": (2500, 5500),
        "clothing": (300, 1500),
        "left_eye": (1500, 3000),
        "right_eye": (1500, 3000),
        "left_eyebrow": (20, 200),
        "right_eyebrow": (20, 200),
        "lips": (300, 1200),
        "beard": (30, 300),
        "mustache": (10, 150),
    },
}
HEADS = sorted(ARCHIVES)


@functools.cache
def _script():
    """The generator script, imported from its file (it is a tool beside the data, not part of the package)."""
    spec = importlib.util.spec_from_file_location("make_ground_truth", GROUND_TRUTH / "make_ground_truth.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up while being built
    spec.loader.exec_module(module)
    return module


def _archive(head: str) -> Path:
    path = REALDATA / ARCHIVES[head]
    if not path.exists():
        reason = f"{path} is absent (the shared real heads are not on this machine)"
        print(reason)
        pytest.skip(reason)
    return path


def _table(head: str) -> pd.DataFrame:
    return pd.read_parquet(GROUND_TRUTH / f"{head}.parquet")


@pytest.fixture(scope="module")
def world() -> dict[str, np.ndarray]:
    """Gaussian centres of each available head at its neutral timestep, read with the project's LAM reader."""
    positions = {}
    for head in HEADS:
        if (REALDATA / ARCHIVES[head]).exists():
            table, rig = read_lam(REALDATA / ARCHIVES[head], timesteps=1)
            positions[head] = globalize(table, rig, rig.neutral_timestep)[gt.POSITION].to_numpy()
    return positions


@pytest.mark.parametrize("head", HEADS)
def test_every_gaussian_is_labelled_exactly_once(head: str, world: dict[str, np.ndarray]) -> None:
    table = _table(head)
    assert list(table.columns) == ["gaussian", "part"]
    assert table["gaussian"].dtype == np.int32
    expected = len(world[head]) if head in world else DOCUMENTED_COUNT
    assert len(table) == expected
    np.testing.assert_array_equal(table["gaussian"].to_numpy(), np.arange(expected))
    assert table["part"].notna().all()


@pytest.mark.parametrize("head", HEADS)
def test_labels_are_the_demo_vocabulary_with_plausible_counts(head: str) -> None:
    counts = _table(head)["part"].value_counts().to_dict()
    assert set(counts) <= PARTS
    assert set(counts) == set(PLAUSIBLE[head]), "every expected part present, no other"
    for part, (low, high) in PLAUSIBLE[head].items():
        assert low <= counts[part] <= high, f"{head} {part}: {counts[part]} outside {low}..{high}"
    for left, right, ratio in (("left_eye", "right_eye", 1.3), ("left_eyebrow", "right_eyebrow", 1.6)):
        assert max(counts[left], counts[right]) <= ratio * min(counts[left], counts[right])


@pytest.mark.parametrize("head", HEADS)
def test_parts_sit_where_a_face_has_them(head: str, world: dict[str, np.ndarray]) -> None:
    _archive(head)
    parts = _table(head)["part"].to_numpy()
    centre = {part: np.median(world[head][parts == part], axis=0) for part in set(parts)}
    for left, right in (("left_eye", "right_eye"), ("left_eyebrow", "right_eyebrow")):
        assert centre[left][0] > 0.01 > -0.01 > centre[right][0], f"{left} must be at +x (the avatar's own left)"
        assert abs(centre[left][0] + centre[right][0]) < 0.015, "the two sides mirror each other"
    x, y, z = 0, 1, 2
    assert centre["left_eyebrow"][y] > centre["left_eye"][y] > centre["lips"][y]
    assert centre["hair"][y] > centre["lips"][y] > centre["clothing"][y]
    assert centre["lips"][z] > centre["skin"][z], "the lips are on the front of the head (+z)"
    if "beard" in centre:
        assert centre["beard"][y] < centre["lips"][y] < centre["mustache"][y] + 0.01
        assert abs(centre["beard"][x]) < 0.01, "the goatee is on the chin's midline"


def test_bad_polygon_files_name_the_file_and_field(tmp_path: Path) -> None:
    script = _script()
    folder = tmp_path / "lam_nyx"
    folder.mkdir()
    (folder / "front.json").write_text(json.dumps({"camera": {}, "level": "medium", "polygons": []}))
    with pytest.raises(AvatarInputError, match=r"front\.json.*'level'.*coarse"):
        script.load_views("lam_nyx", tmp_path)
    (folder / "front.json").write_text(json.dumps({"camera": {"yaw": 0}, "level": "coarse", "default": "keep"}))
    with pytest.raises(AvatarInputError, match=r"front\.json.*'default'.*never to say 'keep'"):
        script.load_views("lam_nyx", tmp_path)
    (folder / "front.json").write_text(json.dumps({"camera": {"yaw": 0}, "level": "coarse", "default": "skin"}))
    with pytest.raises(AvatarInputError, match=r"front\.json.*'camera'.*missing \['pitch', 'distance', 'fov'\]"):
        script.load_views("lam_nyx", tmp_path)
    with pytest.raises(AvatarInputError, match=r"where\.greenness_min"):
        script._meets({"greenness_min": 0.1}, script.colour_features(np.zeros((2, 3))), "front.json")
    with pytest.raises(AvatarInputError, match="expected polygon files"):
        script.load_views("lam_p2-1", tmp_path)


def test_rerunning_the_script_reproduces_the_tables(tmp_path: Path) -> None:
    for head in HEADS:
        _archive(head)
    labels = _script().make(REALDATA, tmp_path)
    for head in HEADS:
        again = pd.read_parquet(tmp_path / f"{head}.parquet")
        pd.testing.assert_frame_equal(again, _table(head))
        np.testing.assert_array_equal(labels[head], _table(head)["part"].to_numpy())


def _two_splat_head(script):
    """Two opaque grey splats side by side, 2 cm apart, facing a camera at yaw 0: a head small enough to check by hand."""
    means = torch.tensor([[-0.01, 0.0, 0.0], [0.01, 0.0, 0.0]])
    splats = Splats(
        means,
        torch.tensor([[1.0, 0.0, 0.0, 0.0]] * 2),
        torch.full((2, 3), 0.002),
        torch.full((2,), 0.9),
        torch.zeros((2, 1, 3)),
    )
    vertices = np.array([[-0.05, -0.05, -0.05], [0.05, 0.05, 0.05]])
    return script.Head("tiny", splats, np.full((2, 3), 0.5), np.zeros((0, 3), np.int64), vertices)


def test_a_close_up_defaulting_to_ignore_votes_only_inside_its_polygons() -> None:
    script = _script()
    head = _two_splat_head(script)
    labels = (*script.PARTS, script.KEEP)
    camera = {"yaw": 0, "pitch": 0, "distance": 0.2, "fov": 30, "size": 128}
    left_half = {"label": "left_eyebrow", "points": [[0, 0], [64, 0], [64, 128], [0, 128]]}  # image left = the -x splat
    votes = {}
    for default in (None, "ignore"):
        view = {"camera": camera, "level": "fine", "default": default, "polygons": [left_half], "source": "v.json"}
        votes[default] = script.view_votes(head, view, script.colour_features(head.rgb), labels)
    brow, keep = labels.index("left_eyebrow"), labels.index(script.KEEP)
    for default in (None, "ignore"):
        assert votes[default][0, brow] > 0.9, "the splat inside the polygon votes for its label, shown whole"
    assert votes[None][1, keep] > 0.9, "a plain close-up's outside votes 'keep the coarse label'"
    assert votes["ignore"][1].sum() == 0.0, "an ignore close-up has no say outside its polygons"
    view = {"camera": camera, "level": "fine", "default": "brow", "polygons": [], "source": "v.json"}
    with pytest.raises(AvatarInputError, match=r"v\.json.*'default'.*'ignore'"):
        script.view_votes(head, view, script.colour_features(head.rgb), labels)


def test_the_removal_sheet_renders_the_head_without_each_part() -> None:
    script = _script()
    head = _two_splat_head(script)
    views = {"v": {"camera": {"yaw": 0, "pitch": 0, "distance": 0.2, "fov": 30}, "level": "fine"}}
    labels = np.array(["left_eyebrow", "skin"])
    camera = script.view_camera({**views["v"]["camera"], "size": 64}, head.centre)
    whole = script.render(head.splats, camera, backend="cpu").rgb
    without = script.render(head.splats.subset(np.array([1])), camera, backend="cpu").rgb
    assert whole[:, :32].min() < without[:, :32].min() - 0.2, "the brow splat is gone from the image's left half"
    np.testing.assert_allclose(whole[:, 40:], without[:, 40:], atol=1e-3)  # the skin splat stays
    sheet = script.removal_sheet(head, labels, views, ["v"], size=64)
    assert sheet.height > 4 * 64, "a row each: the render, without brows, without eyes, without lips/beard/mustache"
