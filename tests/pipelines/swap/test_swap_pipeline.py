"""``kedro run --pipelines=swap`` on two tiny demo avatars, transfer named on the command line."""

from __future__ import annotations

import json

import numpy as np
from kedro.framework.session import KedroSession
from kedro.io.core import Version
from PIL import Image

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.globalize import globalize


def test_swap_transplants_a_beard_and_writes_every_output(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    run_pipeline("swap", swap={"source": "tiny_00", "segments": ["beard"], "target": "tiny_01"})  # as --params nests them
    name = "tiny_00__beard__tiny_01"
    out = project / "data" / "07_model_output" / "swaps" / name
    assert sorted(p.name for p in out.iterdir()) == ["changes.parquet", "global.ply", "point_cloud.ply", "rig.npz"]
    latest = Version(None, None)  # the outputs are versioned: Kedro's own dataset finds the newest
    merged = AvatarPLYDataset(filepath=str(out / "point_cloud.ply"), version=latest).load()
    rig = RigDataset(filepath=str(out / "rig.npz"), version=latest).load()
    target = AvatarPLYDataset(filepath=str(project / "data" / "01_raw" / "avatars" / "tiny_01" / "point_cloud.ply")).load()
    (version,) = [p.name for p in (out / "point_cloud.ply").iterdir()]
    pictures = project / "data" / "08_reporting" / "swaps" / name / version  # one folder per run, the model outputs' version
    check = json.loads((pictures / "ground_truth_check.json").read_text())
    assert check["names"] == ["beard"] and check["transferred"] > 100
    assert len(merged) == len(target) - check["removed"] + check["transferred"]
    landed = np.isin(merged[gt.BINDING].to_numpy()[-check["transferred"] :], rig.regions["beard_zone"]).mean()
    assert check["landing_fraction"] == landed > 0.5  # most of the (tiny, coarse) beard lands in the beard zone
    with KedroSession.create(project_path=project) as session:  # each head's own landmark regions, per face
        faces = {a: session.load_context().catalog.load(f"{a}.regions")["region"].to_numpy() for a in ("tiny_00", "tiny_01")}
    bound = merged[gt.BINDING].to_numpy()[-check["transferred"] :]
    same = (faces["tiny_00"][bound] == faces["tiny_01"][bound]).mean()
    assert check["same_region_fraction"] == same > 0.8  # it lands in the regions it sat in on the source
    world = globalize(merged, rig, 2)  # an ordinary rigged avatar: it animates with the target's rig
    assert np.isfinite(world[gt.POSITION].to_numpy()).all()
    assert gt.BINDING not in AvatarPLYDataset(filepath=str(out / "global.ply"), version=latest).load().columns
    with Image.open(pictures / "animation.gif") as gif:
        assert gif.n_frames == rig.num_timesteps
    assert (pictures / "before_after.png").stat().st_size > 1000
    run_pipeline("swap", swap={"source": "tiny_00", "segments": ["beard"], "target": "tiny_01"})
    assert len(list((out / "point_cloud.ply").iterdir())) == 2  # the earlier result is kept
    assert len(list(pictures.parent.iterdir())) == 2 and (pictures / "before_after.png").exists()  # and its pictures
    with KedroSession.create(project_path=project) as session:  # the catalog serves it as an avatar
        catalog = session.load_context().catalog
        edited = catalog.load(f"swap_{name}.point_cloud")
        assert len(edited) == len(merged) and catalog.load(f"swap_{name}.rig").num_faces == rig.num_faces


def test_unknown_segment_name_is_a_clear_error(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    try:
        run_pipeline("swap", swap={"source": "tiny_01", "segments": ["beard"], "target": "tiny_00"})
    except Exception as exc:  # kedro re-raises the node's error
        assert "tiny_01" in str(exc) and "no segment named" in str(exc)
    else:
        raise AssertionError("a beardless source must not transfer a beard")
