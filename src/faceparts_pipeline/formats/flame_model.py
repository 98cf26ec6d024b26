"""FLAME model and mask pickles (FLAME 2020 ``generic_model.pkl``, 2023 ``flame2023.pkl``, ``FLAME_masks.pkl``) without chumpy.

The official pickles were written with chumpy arrays inside. chumpy no longer installs on current
Python/NumPy, so the unpickler below maps every ``chumpy`` class to a stand-in that keeps the
pickled state, and :func:`as_array` reads the value (``x``) out of it. Nothing of chumpy runs. Read only:
the files are the FLAME licence holder's, never written by the project.
"""

from __future__ import annotations

import io
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from faceparts_pipeline.errors import AvatarInputError

NUM_EXPRESSION = 100  # FLAME 2020 and 2023: the last 100 shapedirs components are expression
REQUIRED_KEYS = ("v_template", "shapedirs", "posedirs", "J_regressor", "weights", "kintree_table", "f")


class ChumpyStandIn:
    """What a pickled ``chumpy.Ch`` becomes: its pickled state, nothing else."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.state: Any = None

    def __setstate__(self, state: Any) -> None:
        self.state = state


class _FlameUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if module == "chumpy" or module.startswith("chumpy."):
            return ChumpyStandIn
        return super().find_class(module, name)


def _unpickle_dict(data: bytes, source: str, what: str) -> dict:
    """The dict inside a (Python 2, latin-1) pickle, chumpy classes standing in."""
    try:
        raw = _FlameUnpickler(io.BytesIO(data), encoding="latin1").load()
    except Exception as exc:  # pickle raises many types on corrupt input
        raise AvatarInputError(source, "pickle", f"expected {what} ({type(exc).__name__}: {exc})") from exc
    if not isinstance(raw, dict):
        raise AvatarInputError(source, "pickle", f"expected {what} holding a dict, found {type(raw).__name__}")
    return raw


def as_array(value: Any, source: str, key: str) -> np.ndarray:
    """A dense float64/int array from an ndarray, a scipy sparse matrix or a chumpy stand-in."""
    if isinstance(value, ChumpyStandIn):
        state = value.state
        if isinstance(state, dict) and "x" in state:
            value = state["x"]
        else:
            raise AvatarInputError(source, key, "expected a chumpy array with its value under 'x'")
    if hasattr(value, "toarray"):  # scipy.sparse (J_regressor)
        value = value.toarray()
    try:
        return np.asarray(value)
    except Exception as exc:
        raise AvatarInputError(source, key, f"expected an array, found {type(value).__name__}") from exc


@dataclass(frozen=True)
class FlameModel:
    """The parts of a FLAME model that linear blend skinning needs (float64; V vertices, J joints)."""

    v_template: np.ndarray  # (V, 3)
    shapedirs: np.ndarray  # (V, 3, S): shape components then NUM_EXPRESSION expression components
    posedirs: np.ndarray  # (V, 3, 9 (J-1))
    j_regressor: np.ndarray  # (J, V)
    weights: np.ndarray  # (V, J)
    parents: np.ndarray  # (J,) parent joint, -1 for the root
    faces: np.ndarray  # (F, 3) int64
    source: str = ""
    teeth: bool = False  # GaussianAvatars' teeth appended (flame.teeth.add_teeth)

    @property
    def num_vertices(self) -> int:
        return int(self.v_template.shape[0])

    @property
    def num_shape(self) -> int:
        return int(self.shapedirs.shape[2]) - NUM_EXPRESSION


def load_flame_model(data: bytes, source: str | Path) -> FlameModel:
    """Parse FLAME model pickle bytes; every missing key or wrong shape names the file and the key."""
    source = str(source)
    raw = _unpickle_dict(data, source, "a FLAME model pickle")
    for key in REQUIRED_KEYS:
        if key not in raw:
            raise AvatarInputError(source, key, f"missing key; a FLAME model has {list(REQUIRED_KEYS)}")
    arr = {k: as_array(raw[k], source, k) for k in REQUIRED_KEYS}
    v = arr["v_template"].astype(np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise AvatarInputError(source, "v_template", f"expected shape (V, 3), found {v.shape}")
    n = v.shape[0]
    joints = arr["kintree_table"].shape[-1] if arr["kintree_table"].ndim == 2 else -1
    expected = {
        "shapedirs": (n, 3, None),
        "posedirs": (n, 3, 9 * (joints - 1)),
        "J_regressor": (joints, n),
        "weights": (n, joints),
        "kintree_table": (2, joints),
        "f": (None, 3),
    }
    for key, shape in expected.items():
        got = arr[key].shape
        if len(got) != len(shape) or any(e is not None and e != g for e, g in zip(shape, got, strict=True)):
            raise AvatarInputError(source, key, f"expected shape {tuple('*' if e is None else e for e in shape)}, found {got}")
    if arr["shapedirs"].shape[2] <= NUM_EXPRESSION:
        raise AvatarInputError(source, "shapedirs", f"expected shape and {NUM_EXPRESSION} expression components")
    for key in ("v_template", "shapedirs", "posedirs", "J_regressor", "weights"):
        if not np.isfinite(arr[key].astype(np.float64)).all():
            raise AvatarInputError(source, key, "expected finite values")
    faces = arr["f"].astype(np.int64)
    if faces.size and (faces.min() < 0 or faces.max() >= n):
        raise AvatarInputError(source, "f", f"expected vertex indices in 0..{n - 1}")
    parents = arr["kintree_table"][0].astype(np.int64).copy()
    parents[0] = -1
    if (parents[1:] < 0).any() or (parents[1:] >= np.arange(1, joints)).any():
        raise AvatarInputError(source, "kintree_table", "expected every joint's parent to come before it")
    return FlameModel(
        v_template=v,
        shapedirs=arr["shapedirs"].astype(np.float64),
        posedirs=arr["posedirs"].astype(np.float64),
        j_regressor=arr["J_regressor"].astype(np.float64),
        weights=arr["weights"].astype(np.float64),
        parents=parents,
        faces=faces,
        source=source,
    )


def load_flame_masks(data: bytes, source: str | Path, num_vertices: int) -> dict[str, np.ndarray]:
    """``FLAME_masks.pkl``: region name -> vertex ids (face, neck, scalp, lips, left_eyeball, ...)."""
    source = str(source)
    raw = _unpickle_dict(data, source, "a FLAME masks pickle")
    masks = {}
    for name, value in raw.items():
        ids = as_array(value, source, str(name)).astype(np.int64).reshape(-1)
        if ids.size and (ids.min() < 0 or ids.max() >= num_vertices):
            raise AvatarInputError(source, str(name), f"expected vertex ids in 0..{num_vertices - 1}")
        masks[str(name)] = ids
    return masks
