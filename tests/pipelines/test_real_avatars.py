"""Avatars brought by a user: GaussianAvatars folders (point_cloud.ply + flame_param.npz + their FLAME
file) and a plain 3DGS capture, configured by id, through the same segment and swap pipelines."""

from __future__ import annotations

import json
import pickle
import shutil

import numpy as np
import pytest
import yaml

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.formats.gaussian_ply import write_gaussian_ply
from faceparts_pipeline.globalize import globalize
from tests.flame.synthetic import model_from_rig, write_flame_params, write_model


def _bring_avatars(project) -> None:
    raw = project / "data" / "01_raw" / "avatars"
    demo_rig = RigDataset(filepath=str(raw / "tiny_00" / "rig.npz")).load()
    flame = project.parent / "my_flame"  # outside the project, as a user's licensed copy would be
    flame.mkdir()
    write_model(model_from_rig(demo_rig), flame / "generic_model.pkl")
    masks = {name: np.unique(demo_rig.faces[faces]) for name, faces in demo_rig.regions.items()}
    (flame / "FLAME_masks.pkl").write_bytes(pickle.dumps(masks))
    for i in range(2):
        folder = raw / f"ga_0{i}"
        folder.mkdir()
        shutil.copy(raw / f"tiny_0{i}" / "point_cloud.ply", folder / "point_cloud.ply")
        write_flame_params(folder / "flame_param.npz", demo_rig.num_vertices, seed=i)
    plain = raw / "capture_00"  # a plain 3DGS capture: global Gaussians, no binding, no rig
    plain.mkdir()
    table = AvatarPLYDataset(filepath=str(raw / "tiny_01" / "point_cloud.ply")).load()
    world = globalize(table, RigDataset(filepath=str(raw / "tiny_01" / "rig.npz")).load(), 0).drop(columns=gt.BINDING)
    (plain / "point_cloud.ply").write_bytes(write_gaussian_ply(world))
    local = project / "conf" / "local"
    (local / "globals.yml").write_text(
        yaml.safe_dump({"flame": {"model": str(flame / "generic_model.pkl"), "masks": str(flame / "FLAME_masks.pkl")}})
    )
    (local / "parameters.yml").write_text(yaml.safe_dump({"avatars": ["ga_00", "ga_01", "capture_00"]}))


def test_gaussianavatars_and_plain_3dgs_avatars_run_like_demo_avatars(project, run_pipeline):
    run_pipeline("synthesize")
    _bring_avatars(project)
    run_pipeline("segment")
    out = project / "data" / "07_model_output"
    for avatar in ("ga_00", "ga_01", "capture_00"):
        assert any((out / avatar / "segments.parquet").iterdir()), avatar
        assert list((out / avatar / "segments").glob("*.ply")), avatar
    run_pipeline("swap", swap={"source": "ga_00", "segments": ["beard"], "target": "ga_01"})
    edited = out / "swaps" / "ga_00__beard__ga_01"
    rig = RigDataset(filepath=str(next((edited / "rig.npz").iterdir()) / "rig.npz")).load()
    assert rig.num_timesteps == 4  # the target's FLAME sequence drives the edited avatar
    with pytest.raises(Exception, match="plain 3DGS"):
        run_pipeline("swap", swap={"source": "capture_00", "segments": ["hair"], "target": "ga_01"})
    run_pipeline("evaluate", evaluate={"image_size": 128, "timesteps": 2, "views": {"front": [0.0, 0.0]}})
    plan = json.loads((project / "data" / "08_reporting" / "evaluation" / "plan.json").read_text())
    assert {p["target"] for p in plan} == {"ga_00", "ga_01"}  # the plain capture is left out, not a failure
    assert (project / "data" / "08_reporting" / "evaluation" / "table1.md").exists()
