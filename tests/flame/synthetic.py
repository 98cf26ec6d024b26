"""Synthetic FLAME model files with the official pickles' keys and structure, chumpy arrays included.

The official FLAME pickles hold ``chumpy.ch.Ch`` objects; to write such a file without chumpy, a
stand-in ``chumpy.ch`` module exists only while pickling (so the file names chumpy's classes).
"""

from __future__ import annotations

import pickle
import sys
import types
from pathlib import Path

import numpy as np
import scipy.sparse

from faceparts_pipeline.rig import Rig

NUM_EXPR = 100


class _Ch:  # pickled by name as chumpy.ch.Ch with its __dict__ as state, like chumpy's own arrays
    def __init__(self, x: np.ndarray) -> None:
        self.x = x
        self._dirty_vars = set()


def _pickle_as_chumpy(obj: dict, path: Path) -> None:
    chumpy, ch = types.ModuleType("chumpy"), types.ModuleType("chumpy.ch")
    _Ch.__module__, _Ch.__qualname__ = "chumpy.ch", "Ch"
    ch.Ch = _Ch
    sys.modules.update({"chumpy": chumpy, "chumpy.ch": ch})
    try:
        path.write_bytes(pickle.dumps(obj, protocol=2))
    finally:
        del sys.modules["chumpy"], sys.modules["chumpy.ch"]


def flame_like_model(
    template: np.ndarray, faces: np.ndarray, jaw_vertices: np.ndarray, num_shape: int = 10, seed: int = 0
) -> dict:
    """A FLAME-structured model on any mesh: 5 joints (root, neck, jaw, eyes), 9*4 pose correctives."""
    rng = np.random.default_rng(seed)
    v = len(template)
    joints = 5
    regressor = np.zeros((joints, v))
    centre = template.mean(0)
    offsets = ([0, -0.1, 0], [0, -0.05, 0], [0, -0.06, 0.05], [0.03, 0.03, 0.08], [-0.03, 0.03, 0.08])
    anchors = [np.argmin(np.linalg.norm(template - (centre + np.array(off)), axis=1)) for off in offsets]
    for j, a in enumerate(anchors):
        regressor[j, a] = 1.0
    weights = np.zeros((v, joints))
    weights[:, 1] = 1.0
    weights[jaw_vertices, 1], weights[jaw_vertices, 2] = 0.3, 0.7
    return {
        "v_template": _Ch(template.astype(np.float64)),
        "shapedirs": _Ch(rng.normal(0, 1e-3, (v, 3, num_shape + NUM_EXPR))),
        "posedirs": rng.normal(0, 1e-4, (v, 3, 9 * (joints - 1))),
        "J_regressor": scipy.sparse.csc_matrix(regressor),
        "weights": _Ch(weights),
        "kintree_table": np.array([[4294967295, 0, 1, 1, 1], [0, 1, 2, 3, 4]], dtype=np.int64),
        "f": faces.astype(np.uint32),
        "bs_style": "lbs",
        "bs_type": "lrotmin",
    }


def write_model(model: dict, path: Path) -> Path:
    _pickle_as_chumpy(model, path)
    return path


def small_model_file(folder: Path) -> Path:
    """A 40-vertex FLAME-like model pickle (10 shape components, 5 joints) in ``folder``."""
    rng = np.random.default_rng(0)
    template = rng.normal(0, 0.1, (40, 3))
    faces = rng.integers(0, 40, (30, 3))
    return write_model(flame_like_model(template, faces, np.arange(20, 40)), folder / "generic_model.pkl")


def write_flame_params(path: Path, num_vertices: int, timesteps: int = 4, num_shape: int = 10, seed: int = 1, **override) -> Path:
    """``flame_param.npz`` with GaussianAvatars' keys: a head turn and a jaw opening over ``timesteps``."""
    rng = np.random.default_rng(seed)
    ramp = np.linspace(0, 1, timesteps)[:, None]
    params = {
        "shape": rng.normal(0, 1, num_shape),
        "expr": rng.normal(0, 0.5, (timesteps, NUM_EXPR)) * ramp,
        "rotation": np.hstack([np.zeros((timesteps, 1)), 0.3 * ramp, np.zeros((timesteps, 1))]),
        "neck_pose": np.zeros((timesteps, 3)),
        "jaw_pose": np.hstack([0.2 * ramp, np.zeros((timesteps, 2))]),
        "eyes_pose": np.zeros((timesteps, 6)),
        "translation": np.zeros((timesteps, 3)),
        "static_offset": rng.normal(0, 1e-4, (1, num_vertices, 3)),
        "dynamic_offset": np.zeros((timesteps, num_vertices, 3)),
    }
    params.update(override)
    np.savez(path, **{k: v for k, v in params.items() if v is not None})
    return path


def model_from_rig(rig: Rig, seed: int = 0) -> dict:
    """A FLAME-structured model on a demo rig's mesh (its jaw region skinned to the jaw joint)."""
    jaw_faces = rig.regions.get("beard_zone", np.zeros(0, dtype=int))
    jaw_vertices = np.unique(rig.faces[jaw_faces])
    return flame_like_model(rig.vertices_at(rig.neutral_timestep), rig.faces, jaw_vertices, seed=seed)
