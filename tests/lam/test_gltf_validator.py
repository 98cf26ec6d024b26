"""The exported ``skin.glb`` is valid glTF 2.0 by the Khronos glTF validator (npm ``gltf-validator``, pinned in ``js/``).

No errors, and no warning that the source did not already carry (LAM's own files have a skinned mesh
under a parent node). ~15 s; skipped without Node.js (or the real heads, for the second), saying why.
"""

from __future__ import annotations

import io
import json
import subprocess
import zipfile
from collections import Counter

import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.formats.avatar_folder import read_lam_files
from faceparts_pipeline.formats.lam_archive import SKIN
from faceparts_pipeline.lam import read_lam, write_lam
from faceparts_pipeline.swap.transfer import merge_segment
from tests.js_tools import JS, node, package_file
from tests.lam.conftest import realdata_path
from tests.lam.test_export import GROUND_TRUTH, _tiny_transfer

SCRIPT = "tests/lam/gltf_validate.mjs"


def issues(glb: bytes, tmp_path, name: str) -> dict:
    """The validator's issues for one .glb: counts, and one message per code."""
    package_file("gltf-validator/package.json")
    path = tmp_path / f"{name}.glb"
    path.write_bytes(glb)
    script = JS.parent / SCRIPT
    done = subprocess.run(
        [node(), str(script), str(JS / "package.json"), str(path)], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def _warnings(report: dict) -> Counter:
    return Counter(m["code"] for m in report["messages"] if m["severity"] <= 1)


def _skin(data: bytes) -> bytes:
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        return archive.read(next(n for n in archive.namelist() if n.endswith(f"/{SKIN}")))


def test_a_tiny_transfer_writes_valid_gltf(tmp_path):
    target_zip, _, rig, result = _tiny_transfer(tmp_path)
    report = issues(_skin(write_lam(result.merged, rig, target_zip.read_bytes())), tmp_path, "tiny")
    assert report["numErrors"] == 0 and report["numWarnings"] == 0, report["messages"][:5]


def test_the_goatee_onto_nyx_writes_valid_gltf(tmp_path):
    nyx_zip, p21_zip = realdata_path("lam_nyx.zip"), realdata_path("lam_p2-1.zip")
    nyx, rig = read_lam(nyx_zip, timesteps=2)
    p21, _ = read_lam(p21_zip, timesteps=2)
    labels = pd.read_parquet(GROUND_TRUTH / "lam_p2-1.parquet")
    goatee = gt.with_attrs(p21.iloc[labels.loc[labels["part"] == "beard", "gaussian"]].reset_index(drop=True), p21)
    merged = merge_segment(nyx, goatee, "replacement", n=2).merged
    report = issues(_skin(write_lam(merged, rig, nyx_zip.read_bytes(), str(nyx_zip))), tmp_path, "nyx_goatee")
    source = issues(read_lam_files(nyx_zip).skin, tmp_path, "nyx")
    assert report["numErrors"] == 0, [m for m in report["messages"] if m["severity"] == 0][:5]
    assert source["numErrors"] > 0  # LAM's own file has errors (byteOffset without bufferView) the export does not copy
    assert _warnings(report) <= _warnings(source)
