"""The catalog datasets read a LAM avatar folder (zip or unpacked) when it has no point_cloud.ply / rig.npz."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from kedro.config import OmegaConfigLoader
from kedro.io.core import DatasetError

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.formats.gaussian_ply import write_gaussian_ply
from faceparts_pipeline.formats.rig_npz import write_rig_npz
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.settings import CONFIG_LOADER_ARGS
from tests.conftest import random_table
from tests.lam.conftest import HEADS, TinyLam, clip_json, mac_members, realdata_path, write_zip

PROJECT = Path(__file__).resolve().parents[2]


def _datasets(folder: Path, **kwargs) -> tuple[AvatarPLYDataset, RigDataset]:
    return (
        AvatarPLYDataset(filepath=str(folder / "point_cloud.ply"), **kwargs),
        RigDataset(filepath=str(folder / "rig.npz"), **kwargs),
    )


def _zip_folder(root: Path, tiny: TinyLam, name: str = "tiny_lam") -> Path:
    folder = root / "avatars" / name
    folder.mkdir(parents=True)
    write_zip(folder / "export.zip", mac_members(tiny))
    return folder


def _unpacked_folder(root: Path, tiny: TinyLam) -> Path:
    folder = root / "avatars" / "unpacked"
    folder.mkdir(parents=True)
    (folder / "skin.glb").write_bytes(tiny.skin)
    (folder / "offset.ply").write_bytes(tiny.offset_ply)
    return folder


@pytest.mark.parametrize("packing", ["zip", "unpacked"])
def test_lam_folder_loads_as_a_consistent_pair(tmp_path: Path, tiny: TinyLam, packing: str) -> None:
    folder = _zip_folder(tmp_path, tiny) if packing == "zip" else _unpacked_folder(tmp_path, tiny)
    gaussians, rig_ds = _datasets(folder, lam_timesteps=5)
    assert gaussians.exists() and rig_ds.exists()
    table, rig = gaussians.load(), rig_ds.load()
    assert table.attrs["avatar_id"] == folder.name and table.attrs["frame"] == "local"
    assert rig.num_timesteps == 5 and table[gt.BINDING].max() < rig.num_faces
    world = globalize(table, rig, 0)[gt.POSITION].to_numpy(np.float64)
    np.testing.assert_allclose(world, tiny.positions + tiny.offsets.astype(np.float64), atol=1e-5)
    again = RigDataset(filepath=str(folder / "rig.npz"), lam_timesteps=5).load()
    np.testing.assert_array_equal(again.vertices, rig.vertices)


def test_clip_beside_the_archive_wins_over_lam_clip(tmp_path: Path, tiny: TinyLam) -> None:
    folder = _zip_folder(tmp_path, tiny)
    jaw_only = tmp_path / "jaw.json"
    jaw_only.write_bytes(clip_json(["jawOpen"], [[1.0]] * 4))
    _, rig_ds = _datasets(folder, lam_clip=str(jaw_only), lam_timesteps=3)
    jaw = rig_ds.load()
    blink_row = np.abs(jaw.vertices[2] - jaw.vertices[0])[12:, 1]  # top row, which only the blink moves (and the turn)
    (folder / "arkit_clip.json").write_bytes(clip_json(["eyeBlinkLeft"], [[1.0]] * 4))
    blink = rig_ds.load()
    assert np.abs(blink.vertices[2] - blink.vertices[0])[12:, 1].max() > blink_row.max() + 0.002
    assert np.abs(blink.vertices[2, :4] - jaw.vertices[2, :4]).max() > 0.005  # the jaw no longer drops


def test_fallback_order(tmp_path: Path, tiny: TinyLam) -> None:
    folder = _zip_folder(tmp_path, tiny)
    ply = random_table(n=7, sh_degree=0, binding_faces=3)
    (folder / "point_cloud.ply").write_bytes(write_gaussian_ply(ply))
    gaussians, rig_ds = _datasets(folder)
    assert len(gaussians.load()) == 7  # point_cloud.ply > LAM
    assert rig_ds.load().num_faces == len(tiny.faces)  # no rig.npz / flame_param.npz: LAM > plain 3DGS
    rig = rig_ds.load()
    small = type(rig)(faces=rig.faces[:3], vertices=rig.vertices[:2], regions={}, neutral_timestep=0)
    (folder / "rig.npz").write_bytes(write_rig_npz(small))
    assert rig_ds.load().num_faces == 3  # rig.npz > LAM


def test_folder_without_any_avatar(tmp_path: Path) -> None:
    folder = tmp_path / "avatars" / "empty"
    folder.mkdir(parents=True)
    gaussians, rig_ds = _datasets(folder)
    assert not gaussians.exists() and not rig_ds.exists()
    with pytest.raises(DatasetError, match="LAM avatar"):
        rig_ds.load()


def test_real_lam_through_the_datasets(tmp_path: Path) -> None:
    folder = tmp_path / "avatars" / "p2"
    folder.mkdir(parents=True)
    (folder / "lam_p2-1.zip").symlink_to(realdata_path(HEADS["p2-1"]))  # linked, never copied
    gaussians, rig_ds = _datasets(folder, lam_clip=str(realdata_path("arkit_clip.json")), lam_timesteps=4)
    table, rig = gaussians.load(), rig_ds.load()
    assert len(table) == 20018 and rig.num_faces == 39904 and rig.num_timesteps == 4
    assert table.attrs["avatar_id"] == "p2"


def test_catalog_entries_pass_the_lam_globals() -> None:
    args = {**CONFIG_LOADER_ARGS, "default_run_env": "base"}  # the project's resolvers (globals use oc.env)
    loader = OmegaConfigLoader(str(PROJECT / "conf"), **args)
    catalog = loader["catalog"]
    for name in ("{avatar}.point_cloud", "{avatar}.rig"):
        assert catalog[name]["lam_clip"] is None and catalog[name]["lam_timesteps"] == 20
