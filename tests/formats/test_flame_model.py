"""FLAME model and mask pickles: read without chumpy; a bad file's error names it and the key."""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.flame_model import load_flame_masks, load_flame_model
from tests.flame.synthetic import small_model_file


@pytest.fixture
def small_model(tmp_path):
    return small_model_file(tmp_path)


def test_chumpy_pickles_load_without_chumpy(small_model):
    assert "chumpy" not in sys.modules
    model = load_flame_model(small_model.read_bytes(), small_model)
    assert model.v_template.shape == (40, 3) and model.shapedirs.shape == (40, 3, 110) and model.num_shape == 10
    assert model.j_regressor.shape == (5, 40) and list(model.parents) == [-1, 0, 1, 1, 1]
    assert "chumpy" not in sys.modules


def test_masks_and_bad_model_files_name_the_key(tmp_path, small_model):
    path = tmp_path / "masks.pkl"
    path.write_bytes(pickle.dumps({"lips": np.array([1, 2, 99])}))
    with pytest.raises(AvatarInputError) as info:
        load_flame_masks(path.read_bytes(), path, 40)
    assert info.value.field == "lips"
    with pytest.raises(AvatarInputError, match="FLAME model pickle"):
        load_flame_model(b"garbage", "x.pkl")
    raw = load_flame_model(small_model.read_bytes(), small_model)
    broken = {"v_template": raw.v_template, "f": raw.faces}
    with pytest.raises(AvatarInputError) as info:
        load_flame_model(pickle.dumps(broken), "y.pkl")
    assert info.value.field == "shapedirs" and "y.pkl" in str(info.value)
