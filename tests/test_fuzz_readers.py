"""Property-based fuzzing of the avatar readers: whatever the bytes, the answer is a valid table or the
project's own error naming the file and a field, never a crash inside a library."""

from __future__ import annotations

import io

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from plyfile import PlyData, PlyElement

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.flame_params import read_flame_params
from faceparts_pipeline.formats.gaussian_ply import read_gaussian_ply, write_gaussian_ply
from faceparts_pipeline.formats.rig_npz import read_rig_npz, write_rig_npz
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.rig import Rig
from tests.conftest import random_table
from tests.flame.synthetic import write_flame_params

SOURCE = "fuzz/avatar/point_cloud.ply"
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
VALID_PLY = write_gaussian_ply(random_table(12, 1, 40, seed=5))
VALID_ARRAY = PlyData.read(io.BytesIO(VALID_PLY))["vertex"].data


def _check(read, data: bytes, source: str) -> None:
    try:
        result = read(data, source)
    except AvatarInputError as exc:
        assert exc.source == source and exc.field, f"error without a field: {exc}"
        return
    if hasattr(result, "columns"):  # a table came back: it must be a valid one
        gt.validate_table(result)


def _ply(array: np.ndarray, text: bool = False) -> bytes:
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(array, "vertex")], text=text).write(buffer)
    return buffer.getvalue()


@FUZZ
@given(cut=st.integers(0, len(VALID_PLY) - 1))
def test_truncated_ply(cut):
    _check(read_gaussian_ply, VALID_PLY[:cut], SOURCE)


@FUZZ
@given(flips=st.lists(st.tuples(st.integers(0, len(VALID_PLY) - 1), st.integers(0, 255)), min_size=1, max_size=8))
def test_corrupted_ply_bytes(flips):
    data = bytearray(VALID_PLY)
    for pos, value in flips:
        data[pos] = value
    _check(read_gaussian_ply, bytes(data), SOURCE)


@FUZZ
@given(count=st.integers(13, 2**62), text=st.booleans())
def test_huge_vertex_count_in_header(count, text):
    data = _ply(VALID_ARRAY, text=text)
    data = data.replace(b"element vertex 12\n", f"element vertex {count}\n".encode(), 1)
    _check(read_gaussian_ply, data, SOURCE)


@FUZZ
@given(
    drop=st.sets(st.sampled_from(VALID_ARRAY.dtype.names), max_size=3),
    extra=st.sets(st.sampled_from(["red", "f_rest_99", "nx2", "binding_1"]), max_size=2),
    retype=st.dictionaries(
        st.sampled_from(VALID_ARRAY.dtype.names), st.sampled_from(["<f8", "<i4", "u1", "<u4", "i1"]), max_size=3
    ),
    poison=st.dictionaries(
        st.sampled_from(VALID_ARRAY.dtype.names), st.sampled_from([np.nan, np.inf, -np.inf, 1e30, -7.5]), max_size=3
    ),
    text=st.booleans(),
)
def test_malformed_properties(drop, extra, retype, poison, text):
    names = [n for n in VALID_ARRAY.dtype.names if n not in drop] + sorted(extra)
    dtype = [(n, retype.get(n, "<f4")) for n in names]
    array = np.zeros(len(VALID_ARRAY), dtype=dtype)
    for n in names:
        source = VALID_ARRAY[n] if n in VALID_ARRAY.dtype.names else np.ones(len(VALID_ARRAY))
        with np.errstate(invalid="ignore", over="ignore"):
            array[n] = (
                source.astype(array.dtype[n], casting="unsafe")
                if array.dtype[n].kind == "f"
                else np.abs(source).astype(np.int64) % 200
            )
    for n, value in poison.items():
        if n in names and array.dtype[n].kind == "f":
            array[n][len(array) // 2] = value
    _check(read_gaussian_ply, _ply(array, text), SOURCE)


def _rig_bytes() -> bytes:
    rng = np.random.default_rng(0)
    return write_rig_npz(Rig(rng.integers(0, 10, (6, 3)), rng.normal(size=(3, 10, 3)).astype(np.float32), {"a": np.arange(3)}))


VALID_RIG = _rig_bytes()


@FUZZ
@given(
    cut=st.integers(0, len(VALID_RIG) - 1),
    flips=st.lists(st.tuples(st.integers(0, len(VALID_RIG) - 1), st.integers(0, 255)), max_size=4),
)
def test_truncated_or_corrupted_rig(cut, flips):
    data = bytearray(VALID_RIG[: max(cut, 1)])
    for pos, value in flips:
        if pos < len(data):
            data[pos] = value
    _check(read_rig_npz, bytes(data), "fuzz/rig.npz")


ARRAYS = st.sampled_from(
    [np.zeros((4, 3)), np.zeros((4, 100)), np.zeros((1, 40, 3)), np.zeros((1, 41, 3)), np.zeros(3), np.full((4, 3), np.nan),
     np.array(["a", "b"]), np.zeros((0, 3)), np.zeros((4, 40, 3)), np.ones((4, 6), dtype=np.int8), np.zeros((2**20 + 1, 0))]
)  # fmt: skip


@FUZZ
@given(
    replace=st.dictionaries(
        st.sampled_from(
            [
                "shape",
                "expr",
                "rotation",
                "neck_pose",
                "jaw_pose",
                "eyes_pose",
                "translation",
                "static_offset",
                "dynamic_offset",
                "faces",
                "vertices",
            ]
        ),
        ARRAYS,
        max_size=4,
    )
)
def test_malformed_npz_archives(tmp_path_factory, replace):
    folder = tmp_path_factory.mktemp("npz")
    path = write_flame_params(folder / "flame_param.npz", 40)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays.update(replace)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    _check(lambda data, source: read_flame_params(data, source, (40, 160), 10), buffer.getvalue(), "fuzz/flame_param.npz")
    _check(read_rig_npz, buffer.getvalue(), "fuzz/rig.npz")


@FUZZ
@given(binding=st.lists(st.integers(-(2**31), 2**31 - 1), min_size=1, max_size=12))
def test_bindings_are_checked_against_the_rig(binding):
    rng = np.random.default_rng(0)
    rig = Rig(rng.integers(0, 10, (6, 3)), rng.normal(size=(2, 10, 3)).astype(np.float32))
    table = random_table(len(binding), 0, 6)
    table[gt.BINDING] = np.asarray(binding, dtype=np.int64).astype(np.int32)
    try:
        globalize(table, rig, 0)
    except AvatarInputError as exc:
        assert exc.field == "binding_0" and "0..5" in str(exc)
    else:
        assert all(0 <= b < 6 for b in binding)


def _compressed() -> bytes:
    from tests.formats.test_compressed_ply import _encode_compressed  # noqa: PLC0415 - test helpers
    from tests.formats.test_splat import _plain  # noqa: PLC0415

    return _encode_compressed(_plain(300, 1), 1)


VALID_COMPRESSED = _compressed()


@FUZZ
@given(
    cut=st.integers(1, len(VALID_COMPRESSED)), flips=st.lists(st.tuples(st.integers(0, 2000), st.integers(0, 255)), max_size=6)
)
def test_truncated_or_corrupted_compressed_ply(cut, flips):
    data = bytearray(VALID_COMPRESSED[:cut])
    for pos, value in flips:
        if pos < len(data):
            data[pos] = value
    _check(read_gaussian_ply, bytes(data), SOURCE)
