"""FLAME vertices per timestep: blend shapes, pose correctives and linear blend skinning (as smplx / GaussianAvatars)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from faceparts_pipeline.formats.flame_model import FlameModel


def blend_shapes(model: FlameModel, shape: np.ndarray, expr: np.ndarray) -> np.ndarray:
    """``(T, V, 3)`` template + shape + expression offsets (``shape`` shared, ``expr`` per timestep)."""
    s = model.shapedirs
    shaped = model.v_template + np.einsum("vcs,s->vc", s[:, :, : len(shape)], shape)
    return shaped[None] + np.einsum("vcs,ts->tvc", s[:, :, model.num_shape : model.num_shape + expr.shape[1]], expr)


def skin(model: FlameModel, shaped: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Pose ``shaped`` ``(T, V, 3)`` with axis-angle ``pose`` ``(T, J, 3)``: correctives, then the joint chain."""
    t, j = pose.shape[:2]
    rot = Rotation.from_rotvec(pose.reshape(-1, 3)).as_matrix().reshape(t, j, 3, 3)
    feature = (rot[:, 1:] - np.eye(3)).reshape(t, -1)  # smplx's pose feature: (R - I) of every non-root joint
    posed = shaped + np.einsum("vcp,tp->tvc", model.posedirs, feature)
    joints = np.einsum("jv,tvc->tjc", model.j_regressor, shaped)
    world = np.zeros((t, j, 4, 4))
    for k in range(j):  # parents come first (checked when the model is read)
        local = np.zeros((t, 4, 4))
        local[:, :3, :3] = rot[:, k]
        parent = model.parents[k]
        local[:, :3, 3] = joints[:, k] - (joints[:, parent] if parent >= 0 else 0.0)
        local[:, 3, 3] = 1.0
        world[:, k] = local if parent < 0 else world[:, parent] @ local
    # each joint's transform relative to its rest position, blended per vertex by the skinning weights
    relative = world.copy()
    relative[:, :, :3, 3] -= np.einsum("tjab,tjb->tja", world[:, :, :3, :3], joints)
    blended = np.einsum("vj,tjab->tvab", model.weights, relative)
    return np.einsum("tvab,tvb->tva", blended[:, :, :3, :3], posed) + blended[:, :, :3, 3]
