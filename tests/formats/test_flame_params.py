"""GaussianAvatars' ``flame_param.npz``: read back as written; checked against the model, errors naming file and key."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.flame_params import read_flame_params, write_flame_params
from tests.flame.synthetic import write_flame_params as write_synthetic_params


def test_written_params_read_back_as_written(tmp_path):
    path = write_synthetic_params(tmp_path / "a.npz", 40)
    params = read_flame_params(path.read_bytes(), path, (40, 160), 10)
    back = read_flame_params(write_flame_params(params), "b/flame_param.npz", (40, 160), 10)
    for name in ("shape", "expr", "pose", "translation", "static_offset", "dynamic_offset"):
        expected, found = getattr(params, name), getattr(back, name)
        assert (expected is None) == (found is None), name
        if expected is not None:
            np.testing.assert_array_equal(found, expected, err_msg=name)


def test_flame_params_are_checked_against_the_model(tmp_path):
    good = write_synthetic_params(tmp_path / "a.npz", 40)
    params = read_flame_params(good.read_bytes(), good, (40, 160), 10)
    assert params.pose.shape == (4, 5, 3) and params.offset_vertices == 40
    for override, field in (
        ({"static_offset": np.zeros((1, 39, 3))}, "static_offset"),
        ({"jaw_pose": np.zeros((3, 3))}, "jaw_pose"),
        ({"expr": np.full((4, 100), np.nan)}, "expr"),
        ({"translation": None}, "translation"),
        ({"shape": np.ones(300)}, "shape"),
    ):
        bad = write_synthetic_params(tmp_path / "b.npz", 40, **override)
        with pytest.raises(AvatarInputError) as info:
            read_flame_params(bad.read_bytes(), bad, (40, 160), 10)
        assert info.value.field == field and "b.npz" in str(info.value)
    with pytest.raises(AvatarInputError, match="readable"):
        read_flame_params(b"not an npz", "c.npz", (40,), 10)
