"""``kedro run --pipelines=synthesize`` on two tiny avatars, through a real KedroSession."""

from __future__ import annotations

import numpy as np
import pandas as pd
from PIL import Image
from plyfile import PlyData

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.pipelines.synthesize import create_pipeline

DESIGN_ORDER = (
    ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
    + [f"f_rest_{i}" for i in range(45)]
    + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3", "binding_0"]
)


def test_one_namespace_per_avatar():
    pipe = create_pipeline(["a", "b"])
    assert {n.name for n in pipe.nodes} == {f"{a}.{n}" for a in "ab" for n in ("synthesize_avatar", "draw_avatar")}
    outputs = ("point_cloud", "rig", "ground_truth", "contact_sheet", "part_sheet", "animation")
    assert pipe.all_outputs() == {f"{a}.{d}" for a in "ab" for d in outputs}


def test_synthesize_writes_avatars_laid_out_like_real_ones(project, run_pipeline):
    run_pipeline("synthesize")
    for avatar in ("tiny_00", "tiny_01"):
        folder = project / "data" / "01_raw" / "avatars" / avatar
        assert sorted(p.name for p in folder.iterdir()) == ["ground_truth.parquet", "point_cloud.ply", "rig.npz"]
        ply = PlyData.read(str(folder / "point_cloud.ply"))
        vertex = ply["vertex"]
        assert [p.name for p in vertex.properties] == DESIGN_ORDER
        assert all(vertex.data.dtype[name] == np.dtype("<f4") for name in DESIGN_ORDER)
        assert 2900 < vertex.count < 3100
        table = AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).load()
        rig = RigDataset(filepath=str(folder / "rig.npz")).load()
        assert table.attrs[gt.ATTR_AVATAR] == avatar and rig.num_timesteps == 4
        truth = pd.read_parquet(folder / "ground_truth.parquet")
        assert len(truth) == len(table) and truth["part"].notna().all()
        assert globalize(table, rig, 3)[gt.POSITION].abs().max().max() < 0.5  # a metre-scale head
        pictures = project / "data" / "08_reporting" / avatar
        assert sorted(p.name for p in pictures.iterdir()) == ["animation.gif", "contact_sheet.png", "ground_truth_parts.png"]
        with Image.open(pictures / "animation.gif") as gif:
            assert gif.n_frames == rig.num_timesteps
        with Image.open(pictures / "contact_sheet.png") as sheet:
            assert sheet.width > 2 * 48 and sheet.height > 2 * 48  # 2 views x 2 timesteps


def test_synthesize_is_deterministic(project, run_pipeline):
    path = project / "data" / "01_raw" / "avatars" / "tiny_01" / "point_cloud.ply"
    run_pipeline("synthesize")
    first = path.read_bytes()
    run_pipeline("synthesize")
    assert path.read_bytes() == first
