"""Segments and transfers' ``global.ply`` are standard 3DGS PLYs: PlayCanvas's splat-transform (SuperSplat's converter)
reads them with the same Gaussian count and bounds, and turns them into SuperSplat's ``.sog``. ~10 s (Node start-ups)."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from tests.js_tools import node, package_file
from tests.lam.conftest import mac_members, make_tiny, write_zip

CLI = "@playcanvas/splat-transform/bin/cli.mjs"


def splat_transform(*args: str) -> str:
    """Run splat-transform; its stdout."""
    done = subprocess.run([node(), str(package_file(CLI)), *args], capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, f"splat-transform {' '.join(args)}: {done.stderr or done.stdout}"
    return done.stdout


def stats(path) -> dict:
    """splat-transform's own reading of a file: count, SH bands, per-column min / max."""
    report = json.loads(splat_transform("-q", str(path), "--stats", "json", "null"))
    (level,) = report["stats"]
    columns = level["columns"]
    low, high = (dict(zip(columns, level["data"][k], strict=True)) for k in ("min", "max"))
    return {"count": report["numGaussians"], "bands": report["shBands"], "min": low, "max": high}


def _global_part(table, rig, rows) -> object:
    """A part as the segment pipeline writes it (``<avatar>.segment_plys``): global at the neutral timestep, no binding."""
    world = globalize(table, rig, rig.neutral_timestep)[rows].drop(columns=gt.BINDING).reset_index(drop=True)
    world.attrs = {**table.attrs, gt.ATTR_FRAME: "global"}
    return world


@pytest.fixture(scope="module")
def parts(tmp_path_factory):
    """A demo avatar's beard (SH degree 3) and a LAM head's Gaussians (SH degree 0), written by the project's PLY dataset."""
    folder = tmp_path_factory.mktemp("parts")
    demo = synthesize_avatar("demo_00", 0, 1500, 2, seed=5)
    beard = (demo.ground_truth["part"] == "beard").to_numpy()
    lam_zip = write_zip(folder / "tiny.zip", mac_members(make_tiny()))
    lam, lam_rig = read_lam(lam_zip, timesteps=2)
    out = {}
    for name, table in (
        ("demo_beard", _global_part(demo.gaussians, demo.rig, beard)),
        ("tiny_lam", _global_part(lam, lam_rig, np.ones(len(lam), dtype=bool))),
    ):
        path = folder / f"{name}.ply"
        AvatarPLYDataset(filepath=str(path)).save(table)
        out[name] = (path, table)
    return out


@pytest.mark.parametrize("name", ["demo_beard", "tiny_lam"])
def test_splat_transform_reads_a_part_with_its_count_and_bounds(parts, name):
    path, table = parts[name]
    seen = stats(path)
    assert seen["count"] == len(table) > 0
    assert seen["bands"] == gt.sh_degree_of(table)
    for axis in gt.POSITION:
        values = table[axis].to_numpy()
        assert seen["min"][axis] == pytest.approx(values.min(), abs=1e-5)
        assert seen["max"][axis] == pytest.approx(values.max(), abs=1e-5)


def test_a_part_becomes_a_supersplat_sog_with_every_gaussian(parts, tmp_path):
    """The documented one-liner (docs/export.md): segment .ply -> .sog (SOG compression on the CPU)."""
    path, table = parts["demo_beard"]
    sog = tmp_path / "beard.sog"
    splat_transform("-q", "-w", "-g", "cpu", str(path), str(sog))  # -g cpu: no WebGPU adapter needed
    seen = stats(sog)
    assert seen["count"] == len(table)
    for axis in gt.POSITION:
        assert seen["min"][axis] == pytest.approx(table[axis].min(), abs=1e-3)  # SOG quantises positions
        assert seen["max"][axis] == pytest.approx(table[axis].max(), abs=1e-3)
