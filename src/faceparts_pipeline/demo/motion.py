"""The demo rig's motion: jaw, smile, brow raise and head rotation about the neck.

Skinning weights come from the vertices' positions on the neutral mesh; each timestep blends a
few smooth deformations, like a tiny blendshape + one-joint skinning rig.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from faceparts_pipeline.demo import head_mesh as hm


@dataclass(frozen=True)
class Pose:
    """Expression and head pose at one timestep (radians; expression weights in 0..1)."""

    jaw: float = 0.0
    smile: float = 0.0
    brow: float = 0.0
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0


def motion_sequence(num_timesteps: int) -> list[Pose]:
    """Timestep 0 is neutral; then jaw, smile, brows, yaw, pitch, roll and a combined move."""
    if num_timesteps < 1:
        raise ValueError("the rig needs at least one timestep")
    t = np.linspace(0.0, 1.0, num_timesteps)
    poses = []
    for s in t:

        def bump(a: float, b: float, s: float = s) -> float:
            return float(np.sin(np.pi * np.clip((s - a) / (b - a), 0, 1)))

        poses.append(
            Pose(
                jaw=0.30 * bump(0.02, 0.30) + 0.2 * bump(0.8, 1.0),
                smile=1.0 * bump(0.20, 0.45) + 0.6 * bump(0.8, 1.0),
                brow=1.0 * bump(0.35, 0.60),
                yaw=0.45 * np.sin(2 * np.pi * np.clip((s - 0.45) / 0.35, 0, 1)),
                pitch=0.25 * bump(0.6, 0.8) - 0.15 * bump(0.8, 1.0),
                roll=0.2 * bump(0.7, 0.9),
            )
        )
    poses[0] = Pose()
    return poses


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


@dataclass(frozen=True)
class SkinWeights:
    jaw: np.ndarray
    smile_left: np.ndarray
    smile_right: np.ndarray
    brow: np.ndarray
    head: np.ndarray


def skin_weights(mesh: hm.HeadMesh) -> SkinWeights:
    """Per-vertex weights of each deformation, from the neutral mesh."""
    x, y, z = mesh.vertices.T
    head_like = np.isin(mesh.vertex_part, ["head", "left_eye", "right_eye"])
    front = _smoothstep(-0.03, 0.03, z)
    jaw = head_like * front * (1 - _smoothstep(hm.MOUTH - 0.006, hm.MOUTH + 0.001, y))
    jaw *= 1 - _smoothstep(0.045, 0.075, np.abs(x)) * (1 - _smoothstep(-0.09, -0.07, -y))
    jaw = np.maximum(jaw, (mesh.vertex_part == "head") * (y < -0.1) * front)
    corner = lambda side: np.exp(-(((x - side * 0.024) / 0.012) ** 2) - ((y - hm.MOUTH) / 0.01) ** 2) * front * head_like
    brow = np.exp(-(((y - hm.BROW_LEVEL) / 0.013) ** 2)) * _smoothstep(0.0, 0.04, z) * (mesh.vertex_part == "head")
    head = np.where(head_like, 1.0, 0.0)
    neck = mesh.vertex_part == "neck"
    head[neck] = _smoothstep(-0.16, -0.11, y[neck])
    return SkinWeights(jaw=jaw, smile_left=corner(1.0), smile_right=corner(-1.0), brow=brow, head=head)


JAW_PIVOT = np.array([0.0, hm.EYE_LEVEL - 0.02, -0.01])
NECK_PIVOT = np.array([0.0, -0.14, -0.01])


def deform(mesh: hm.HeadMesh, weights: SkinWeights, pose: Pose) -> np.ndarray:
    """Vertices of ``mesh`` in ``pose``."""
    v = mesh.vertices.copy()
    jaw_rot = Rotation.from_rotvec([pose.jaw, 0.0, 0.0]).as_matrix()
    opened = (v - JAW_PIVOT) @ jaw_rot.T + JAW_PIVOT
    v += weights.jaw[:, None] * (opened - v)
    for side, w in ((1.0, weights.smile_left), (-1.0, weights.smile_right)):
        v += pose.smile * w[:, None] * np.array([side * 0.005, 0.006, -0.003])
    v[:, 1] += pose.brow * 0.007 * weights.brow
    head_rot = Rotation.from_euler("YXZ", [pose.yaw, pose.pitch, pose.roll]).as_matrix()
    turned = (v - NECK_PIVOT) @ head_rot.T + NECK_PIVOT
    v += weights.head[:, None] * (turned - v)
    return v
