"""``rig.npz``: a rig reads back as written, and a bad archive's error names the file, the array and what was expected."""

from __future__ import annotations

import io

import numpy as np
import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.rig_npz import read_rig_npz, write_rig_npz
from faceparts_pipeline.rig import Rig


def test_a_rig_reads_back_as_written():
    rng = np.random.default_rng(0)
    rig = Rig(
        faces=rng.integers(0, 10, (6, 3)).astype(np.int64),
        vertices=rng.normal(size=(3, 10, 3)).astype(np.float32),
        regions={"scalp": np.array([0, 2], np.int64), "lips": np.array([5], np.int64)},
        neutral_timestep=2,
    )
    back = read_rig_npz(write_rig_npz(rig), "a/rig.npz")
    np.testing.assert_array_equal(back.faces, rig.faces)
    np.testing.assert_array_equal(back.vertices, rig.vertices)
    assert back.neutral_timestep == 2 and back.regions.keys() == rig.regions.keys()
    for name, faces in rig.regions.items():
        np.testing.assert_array_equal(back.regions[name], faces)


def _npz(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@pytest.mark.parametrize(
    "arrays,field,expected",
    [
        ({"vertices": np.zeros((1, 3, 3), np.float32)}, "faces", "missing array"),
        ({"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((3, 3), np.float32)}, "vertices", "shape \\(T, V, 3\\)"),
        ({"faces": np.array([[0, 1, 5]]), "vertices": np.zeros((1, 3, 3), np.float32)}, "faces", "vertex indices in 0..2"),
        ({"faces": np.array([[0, 1, 2]]), "vertices": np.full((1, 3, 3), np.nan, np.float32)}, "vertices", "finite"),
        (
            {"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((1, 3, 3), np.float32), "neutral_timestep": np.array(4)},
            "neutral_timestep",
            "expected 0..0",
        ),
        (
            {"faces": np.array([[0, 1, 2]]), "vertices": np.zeros((1, 3, 3), np.float32), "region__scalp": np.array([3])},
            "region__scalp",
            "face indices in 0..0",
        ),
    ],
)
def test_bad_rig_names_file_field_and_expected(arrays, field, expected):
    with pytest.raises(AvatarInputError, match=rf"^a/rig.npz, field '{field}': .*{expected}"):
        read_rig_npz(_npz(**arrays), "a/rig.npz")


def test_not_an_npz_is_refused_naming_the_archive():
    with pytest.raises(AvatarInputError, match=r"^a/rig.npz, field 'archive': expected a readable .npz rig archive"):
        read_rig_npz(b"not a zip", "a/rig.npz")
