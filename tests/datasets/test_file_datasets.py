"""AvatarPLYDataset and RigDataset, with the versioned / unversioned tests kedro-datasets' own datasets have.

Both datasets share one suite (parametrised over the dataset kind); format-specific checks follow.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import pytest
from kedro.io.core import PROTOCOL_DELIMITER, DatasetError, Version, generate_timestamp

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.rig import Rig
from tests.conftest import random_table


@dataclass(frozen=True)
class Kind:
    cls: type
    filename: str
    make: Callable[[int], Any]
    same: Callable[[Any, Any], None]
    corrupt: Callable[[Any], Any]


def _same_table(a, b) -> None:
    assert list(a.columns) == list(b.columns)
    np.testing.assert_array_equal(a.to_numpy(), b.to_numpy())


def _rig(seed: int) -> Rig:
    rng = np.random.default_rng(seed)
    return Rig(
        faces=rng.integers(0, 30, (40, 3)),
        vertices=rng.normal(size=(3, 30, 3)).astype(np.float32),
        regions={"scalp": np.arange(5), "beard_zone": np.arange(10, 20)},
        neutral_timestep=1,
    )


def _same_rig(a: Rig, b: Rig) -> None:
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.neutral_timestep == b.neutral_timestep
    assert a.regions.keys() == b.regions.keys()
    for k in a.regions:
        np.testing.assert_array_equal(a.regions[k], b.regions[k])


def _nan_table(table):
    broken = table.copy()
    broken["x"] = np.float32(np.nan)
    return broken


def _bad_rig(rig: Rig) -> Rig:
    return Rig(faces=rig.faces + 1000, vertices=rig.vertices)


KINDS = {
    "ply": Kind(AvatarPLYDataset, "point_cloud.ply", lambda seed: random_table(64, 3, 100, seed=seed), _same_table, _nan_table),
    "rig": Kind(RigDataset, "rig.npz", _rig, _same_rig, _bad_rig),
}


@pytest.fixture(params=sorted(KINDS))
def kind(request) -> Kind:
    return KINDS[request.param]


@pytest.fixture
def filepath(tmp_path, kind) -> str:
    return (tmp_path / "demo_x" / kind.filename).as_posix()


@pytest.fixture
def dataset(kind, filepath):
    return kind.cls(filepath=filepath)


@pytest.fixture
def versioned(kind, filepath, load_version, save_version):
    return kind.cls(filepath=filepath, version=Version(load_version, save_version))


@pytest.fixture
def data(kind):
    return kind.make(0)


class TestFileDataset:
    def test_save_and_load(self, kind, dataset, data):
        dataset.save(data)
        kind.same(dataset.load(), data)

    def test_exists(self, dataset, data):
        assert not dataset.exists()
        dataset.save(data)
        assert dataset.exists()

    def test_save_leaves_no_temporary_files(self, kind, dataset, data, filepath):
        dataset.save(data)
        assert [p.name for p in Path(filepath).parent.iterdir()] == [kind.filename]

    def test_failed_save_keeps_previous_file(self, kind, dataset, data, filepath):
        dataset.save(data)
        before = Path(filepath).read_bytes()
        with pytest.raises(DatasetError):
            dataset.save(kind.corrupt(data))
        assert Path(filepath).read_bytes() == before
        assert [p.name for p in Path(filepath).parent.iterdir()] == [kind.filename]

    def test_load_missing_file(self, dataset):
        with pytest.raises(DatasetError, match="Failed while loading data from"):
            dataset.load()

    def test_bad_file_error_names_it(self, kind, dataset, filepath):
        Path(filepath).parent.mkdir(parents=True)
        Path(filepath).write_bytes(b"ply\nformat binary_little_endian 1.0\nend_header\n")
        with pytest.raises(DatasetError, match=kind.filename):
            dataset.load()

    @pytest.mark.parametrize("prefix,protocol", [("", "file"), ("file://", "file"), ("memory://", "memory")])
    def test_protocol_usage(self, kind, prefix, protocol):
        filepath = f"{prefix}/tmp/a/{kind.filename}"
        ds = kind.cls(filepath=filepath)
        assert ds._protocol == protocol
        assert str(ds._filepath) == filepath.split(PROTOCOL_DELIMITER, 1)[-1]
        assert isinstance(ds._filepath, PurePosixPath)

    def test_save_and_load_on_another_filesystem(self, kind, data):
        ds = kind.cls(filepath=f"memory://avatars/demo_m/{kind.filename}")
        ds.save(data)
        assert ds.exists()
        kind.same(ds.load(), data)
        ds.release()


class TestFileDatasetVersioned:
    def test_version_str_repr(self, kind, load_version, save_version):
        filepath = f"test/{kind.filename}"
        ds = kind.cls(filepath=filepath)
        ds_versioned = kind.cls(filepath=filepath, version=Version(load_version, save_version))
        assert filepath in str(ds)
        assert "version" not in str(ds)
        assert filepath in str(ds_versioned)
        assert f"version=Version(load={load_version}, save='{save_version}')" in str(ds_versioned)
        assert kind.cls.__name__ in str(ds_versioned)
        assert "protocol" in str(ds_versioned)

    def test_save_and_load(self, kind, versioned, data):
        versioned.save(data)
        kind.same(versioned.load(), data)

    def test_no_versions(self, kind, versioned):
        with pytest.raises(DatasetError, match=rf"Did not find any versions for .*{kind.cls.__name__}\(.+\)"):
            versioned.load()

    def test_exists(self, versioned, data):
        assert not versioned.exists()
        versioned.save(data)
        assert versioned.exists()

    def test_prevent_overwrite(self, kind, versioned, data):
        versioned.save(data)
        pattern = rf"Save path '.+' for .*{kind.cls.__name__}\(.+\) must not exist if versioning is enabled\."
        with pytest.raises(DatasetError, match=pattern):
            versioned.save(data)

    @pytest.mark.parametrize("load_version", ["2019-01-01T23.59.59.999Z"], indirect=True)
    @pytest.mark.parametrize("save_version", ["2019-01-02T00.00.00.000Z"], indirect=True)
    def test_save_version_warning(self, kind, versioned, load_version, save_version, data):
        pattern = f"Save version '{save_version}' did not match load version '{load_version}' for .*{kind.cls.__name__}"
        with pytest.warns(UserWarning, match=pattern):
            versioned.save(data)

    def test_versioning_existing_dataset(self, dataset, versioned, data):
        dataset.save(data)
        assert dataset.exists()
        assert dataset._filepath == versioned._filepath
        pattern = f"(?=.*file with the same name already exists in the directory)(?=.*{versioned._filepath.parent.as_posix()})"
        with pytest.raises(DatasetError, match=pattern):
            versioned.save(data)
        Path(dataset._filepath.as_posix()).unlink()
        versioned.save(data)
        assert versioned.exists()

    def test_earlier_versions_are_kept(self, kind, filepath, data):
        kind.cls(filepath=filepath, version=Version(None, generate_timestamp())).save(data)
        newer = kind.make(5)
        kind.cls(filepath=filepath, version=Version(None, "9999-01-01T00.00.00.000Z")).save(newer)
        versions = sorted(p.name for p in Path(filepath).iterdir())
        assert len(versions) == 2
        kind.same(kind.cls(filepath=filepath, version=Version(None, None)).load(), newer)
        kind.same(kind.cls(filepath=filepath, version=Version(versions[0], None)).load(), data)


def test_avatar_id_defaults_to_folder_and_can_be_set(tmp_path):
    path = (tmp_path / "subject_218" / "point_cloud.ply").as_posix()
    AvatarPLYDataset(filepath=path).save(random_table(5, 0, 3))
    loaded = AvatarPLYDataset(filepath=path).load()
    assert loaded.attrs[gt.ATTR_AVATAR] == "subject_218"
    assert loaded.attrs[gt.ATTR_SOURCE] == path
    assert AvatarPLYDataset(filepath=path, avatar_id="s306").load().attrs[gt.ATTR_AVATAR] == "s306"


@pytest.mark.parametrize(
    "arrays,field",
    [
        ({"vertices": np.zeros((1, 3, 3), np.float32)}, "faces"),
        ({"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((3, 3), np.float32)}, "vertices"),
        ({"faces": np.array([[0, 1, 5]]), "vertices": np.zeros((1, 3, 3), np.float32)}, "faces"),
        ({"faces": np.array([[0, 1, 2]]), "vertices": np.full((1, 3, 3), np.nan, np.float32)}, "vertices"),
        (
            {"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((1, 3, 3), np.float32), "neutral_timestep": np.array(4)},
            "neutral_timestep",
        ),
        (
            {"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((1, 3, 3), np.float32), "region__scalp": np.array([3])},
            "region__scalp",
        ),
    ],
)
def test_bad_rig_names_file_and_field(tmp_path, arrays, field):
    path = tmp_path / "a" / "rig.npz"
    path.parent.mkdir()
    np.savez(path, **arrays)
    with pytest.raises(DatasetError, match=rf"rig.npz, field '{field}'"):
        RigDataset(filepath=path.as_posix()).load()
