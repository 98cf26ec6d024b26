"""Pinhole cameras (OpenCV convention: x right, y down, z forward) and orbits around a head."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    """Intrinsics in pixels and a 4x4 world-to-camera matrix."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    world_to_camera: np.ndarray  # (4, 4)

    @property
    def position(self) -> np.ndarray:
        """Camera centre in world coordinates."""
        rot, trans = self.world_to_camera[:3, :3], self.world_to_camera[:3, 3]
        return -rot.T @ trans

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates ``(N, 2)`` and depths ``(N,)`` of world points."""
        cam = points @ self.world_to_camera[:3, :3].T + self.world_to_camera[:3, 3]
        z = cam[:, 2]
        return np.stack([self.fx * cam[:, 0] / z + self.cx, self.fy * cam[:, 1] / z + self.cy], axis=1), z


def look_at(eye: np.ndarray, target: np.ndarray, up: tuple[float, float, float] = (0.0, 1.0, 0.0)) -> np.ndarray:
    """World-to-camera matrix of a camera at ``eye`` looking at ``target`` with ``up`` on screen up."""
    eye, target, up = (np.asarray(a, dtype=np.float64) for a in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)  # camera x (screen right); y points down
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rot = np.stack([right, down, forward])
    matrix = np.eye(4)
    matrix[:3, :3] = rot
    matrix[:3, 3] = -rot @ eye
    return matrix


def orbit_camera(
    yaw_deg: float,
    pitch_deg: float = 0.0,
    distance: float = 0.75,
    target: tuple[float, float, float] = (0.0, -0.02, 0.0),
    size: int | tuple[int, int] = 512,
    fov_deg: float = 30.0,
) -> Camera:
    """A camera on a sphere around ``target``: yaw 0 looks at the face (+z), 90 at the left side."""
    width, height = (size, size) if isinstance(size, int) else size
    yaw, pitch = np.deg2rad(yaw_deg), np.deg2rad(pitch_deg)
    offset = distance * np.array([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)])
    eye = np.asarray(target) + offset
    focal = 0.5 * height / np.tan(0.5 * np.deg2rad(fov_deg))
    return Camera(width, height, focal, focal, width / 2.0, height / 2.0, look_at(eye, np.asarray(target)))


VIEWS = {"front": (0.0, 0.0), "three_quarter": (40.0, 5.0), "side": (90.0, 0.0)}


def standard_views(size: int = 512, distance: float = 0.75) -> dict[str, Camera]:
    """Front, three-quarter and side views of a head at the origin."""
    return {name: orbit_camera(yaw, pitch, distance, size=size) for name, (yaw, pitch) in VIEWS.items()}
