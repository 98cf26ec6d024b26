"""PLY <-> Gaussian table: bit-exact round trips, the property order of docs/architecture.md, clear errors."""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from kedro_datasets.pandas import ParquetDataset
from plyfile import PlyData, PlyElement

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.gaussian_ply import read_gaussian_ply, write_gaussian_ply
from tests.conftest import random_table


def _ply_bytes(array: np.ndarray, text: bool = False) -> bytes:
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(array, "vertex")], text=text).write(buffer)
    return buffer.getvalue()


def _structured(table: pd.DataFrame) -> np.ndarray:
    return PlyData.read(io.BytesIO(write_gaussian_ply(table)))["vertex"].data


@pytest.mark.parametrize("sh_degree", [0, 1, 2, 3])
@pytest.mark.parametrize("rigged", [True, False])
def test_round_trip_is_bit_exact(sh_degree, rigged):
    table = random_table(200, sh_degree, 5000 if rigged else None, seed=sh_degree)
    data = write_gaussian_ply(table)
    back = read_gaussian_ply(data, "mem/avatar_x/point_cloud.ply")
    assert list(back.columns) == list(table.columns)
    for name in table.columns:
        np.testing.assert_array_equal(
            back[name].to_numpy().view(np.uint32 if name != gt.BINDING else np.int32),
            table[name].to_numpy().view(np.uint32 if name != gt.BINDING else np.int32),
        )
    assert back.attrs[gt.ATTR_SH_DEGREE] == sh_degree
    assert back.attrs[gt.ATTR_AVATAR] == "avatar_x"
    assert len(back.attrs[gt.ATTR_CHECKSUM]) == 64
    assert back.attrs[gt.ATTR_FRAME] == ("local" if rigged else "global")
    assert write_gaussian_ply(back) == data  # PLY -> table -> PLY is the same file


def test_written_properties_follow_design_order():
    names = list(_structured(random_table(5, 3, 10)).dtype.names)
    expected = (
        ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
        + [f"f_rest_{i}" for i in range(45)]
        + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3", "binding_0"]
    )
    assert names == expected
    assert all(_structured(random_table(5, 3, 10)).dtype[n] == np.dtype("<f4") for n in names)


def test_sh_degree_inferred_from_rest_count():
    for degree, rest in [(0, 0), (1, 9), (2, 24), (3, 45)]:
        table = read_gaussian_ply(write_gaussian_ply(random_table(3, degree, None)), "a/b.ply")
        assert gt.sh_degree_of(table) == degree
        assert sum(c.startswith("f_rest_") for c in table.columns) == rest


def test_parquet_round_trip_keeps_types_and_metadata(tmp_path):
    table = read_gaussian_ply(write_gaussian_ply(random_table(20, 2, 30)), "x/demo_a/point_cloud.ply")
    dataset = ParquetDataset(filepath=str(tmp_path / "gaussians.parquet"))
    dataset.save(table)
    back = dataset.load()
    pd.testing.assert_frame_equal(back, table)
    assert back.attrs == table.attrs
    assert back[gt.BINDING].dtype == np.int32 and back["x"].dtype == np.float32


def _base_array(n: int = 4) -> np.ndarray:
    return _structured(random_table(n, 1, 10))


def _drop(array: np.ndarray, name: str) -> np.ndarray:
    keep = [n for n in array.dtype.names if n != name]
    out = np.empty(len(array), dtype=[(n, array.dtype[n]) for n in keep])
    for n in keep:
        out[n] = array[n]
    return out


def _retype(array: np.ndarray, name: str, dtype: str) -> np.ndarray:
    out = np.empty(len(array), dtype=[(n, dtype if n == name else array.dtype[n]) for n in array.dtype.names])
    for n in array.dtype.names:
        out[n] = array[n]
    return out


def _error(data: bytes) -> AvatarInputError:
    with pytest.raises(AvatarInputError) as info:
        read_gaussian_ply(data, "avatars/bad/point_cloud.ply")
    assert "avatars/bad/point_cloud.ply" in str(info.value)
    return info.value


@pytest.mark.parametrize("missing", ["x", "f_dc_1", "opacity", "scale_2", "rot_0"])
def test_missing_property_names_it(missing):
    assert _error(_ply_bytes(_drop(_base_array(), missing))).field == missing


def test_wrong_type_names_property():
    err = _error(_ply_bytes(_retype(_base_array(), "scale_1", "<f8")))
    assert err.field == "scale_1" and "float32" in str(err)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_values_named(bad):
    array = _base_array()
    array["opacity"][2] = bad
    err = _error(_ply_bytes(array))
    assert err.field == "opacity" and "vertex 2" in str(err)


def test_truncated_file():
    data = write_gaussian_ply(random_table(100, 3, 10))
    err = _error(data[: len(data) - 1000])
    assert "readable" in str(err)


def test_binding_must_be_whole_and_non_negative():
    array = _base_array()
    array["binding_0"][1] = 2.5
    assert _error(_ply_bytes(array)).field == "binding_0"
    array["binding_0"][1] = -1
    assert _error(_ply_bytes(array)).field == "binding_0"


def test_unknown_property_and_gappy_rest_are_refused():
    array = _base_array()
    extra = np.empty(len(array), dtype=array.dtype.descr + [("filter_3D", "<f4")])
    for n in array.dtype.names:
        extra[n] = array[n]
    assert _error(_ply_bytes(extra)).field == "filter_3D"
    assert _error(_ply_bytes(_drop(array, "f_rest_3"))).field == "f_rest_*"


def test_zero_quaternion_refused():
    array = _base_array()
    for c in gt.ROTATION:
        array[c][0] = 0.0
    assert "quaternion" in str(_error(_ply_bytes(array)))


def test_not_a_ply_and_no_vertex_element():
    assert "readable" in str(_error(b"hello world, not a ply"))
    face = np.zeros(2, dtype=[("a", "<f4")])
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(face, "face")]).write(buffer)
    assert _error(buffer.getvalue()).field == "vertex"


def test_missing_normals_default_to_zero():
    array = _base_array()
    for c in gt.NORMAL:
        array = _drop(array, c)
    table = read_gaussian_ply(_ply_bytes(array), "a/b/point_cloud.ply")
    assert (table[gt.NORMAL].to_numpy() == 0).all()


def test_unnormalised_quaternions_are_normalised_on_read_and_unit_ones_kept_exactly():
    array = _base_array()
    rot = np.stack([array[c] for c in gt.ROTATION], axis=1).astype(np.float64)
    array["rot_0"][:3] *= np.float32(7.5)  # as GaussianAvatars writes them: any length
    table = read_gaussian_ply(_ply_bytes(array), "a/b/point_cloud.ply")
    quats = table[gt.ROTATION].to_numpy(np.float64)
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-6)
    expected = rot[:3].copy()
    expected[:, 0] *= 7.5
    np.testing.assert_allclose(quats[:3], expected / np.linalg.norm(expected, axis=1, keepdims=True), atol=1e-6)
    again = read_gaussian_ply(write_gaussian_ply(table), "a/b/point_cloud.ply")  # unit now: read back bit for bit
    np.testing.assert_array_equal(again[gt.ROTATION].to_numpy().view(np.uint32), table[gt.ROTATION].to_numpy().view(np.uint32))


@pytest.mark.parametrize("degree", [0, 1, 2, 3])
def test_sh_degree_is_taken_from_the_file(degree):
    data = write_gaussian_ply(random_table(20, degree, 10))
    table = read_gaussian_ply(data, "a/b/point_cloud.ply")
    assert table.attrs[gt.ATTR_SH_DEGREE] == degree
    assert sum(c.startswith("f_rest_") for c in table.columns) == 3 * ((degree + 1) ** 2 - 1)


def _encoded(array: np.ndarray, fmt: str, before: PlyElement | None = None) -> bytes:
    """``array`` as a PLY in ``fmt`` (ascii, binary_little_endian, binary_big_endian), optionally after another element."""
    buffer = io.BytesIO()
    elements = ([before] if before is not None else []) + [PlyElement.describe(array, "vertex")]
    byte_order = {"ascii": "=", "binary_little_endian": "<", "binary_big_endian": ">"}[fmt]
    PlyData(elements, text=fmt == "ascii", byte_order=byte_order).write(buffer)
    return buffer.getvalue()


def _faces() -> PlyElement:
    faces = np.empty(2, dtype=[("vertex_indices", "O")])
    faces["vertex_indices"] = [np.array([0, 1, 2], "i4"), np.array([1, 2, 3], "i4")]
    return PlyElement.describe(faces, "face")


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("before", [None, "scalar", "list"])
def test_every_layout_reads_to_the_same_table(fmt, before):
    """The zero-copy view (binary little-endian, scalar properties) and plyfile's own reader (everything else)
    give the same table bit for bit, also when another element comes before the vertices."""
    table = random_table(40, 3, 10, seed=4)
    other = {None: None, "list": _faces(), "scalar": PlyElement.describe(np.zeros(3, dtype=[("a", "<f4"), ("b", "u1")]), "meta")}
    data = _encoded(_structured(table), fmt, other[before])
    got = read_gaussian_ply(data, "a/b/point_cloud.ply")
    floats = gt.float_columns(3)
    np.testing.assert_array_equal(got[floats].to_numpy().view(np.uint32), table[floats].to_numpy().view(np.uint32))
    np.testing.assert_array_equal(got[gt.BINDING].to_numpy(), table[gt.BINDING].to_numpy())


@pytest.mark.parametrize("before", [None, "list"])
def test_truncated_binary_file_is_refused_on_either_path(before):
    data = _encoded(_structured(random_table(30, 0, 5, seed=2)), "binary_little_endian", _faces() if before else None)
    err = _error(data[:-7])  # plyfile names the property it stopped in
    assert "early end-of-file" in str(err) and err.field in [*gt.float_columns(0), "binding_0"]
