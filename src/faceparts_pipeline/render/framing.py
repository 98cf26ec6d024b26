"""Cameras placed from the avatar itself: its head's centre, size, up and facing direction.

Avatars come in metres or centimetres, y-up or y-down, at the origin or 1.6 m above the floor, so
no camera is placed in absolute world coordinates. :func:`head_frame` measures the head on the
rig's neutral mesh (or, for a plain capture, on its Gaussian centres); :func:`framed_camera` puts a
camera at a yaw / pitch around that frame and a distance in head sizes.

``up`` and ``front`` are the avatar's own axes. Every rigged kind this project reads (GaussianAvatars /
FLAME, LAM, the demo heads) is y-up with the face towards +z, which is the default; a capture
that differs sets ``render.up`` / ``render.front`` (e.g. ``[0, -1, 0]`` for a y-down COLMAP scene).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.render.camera import Camera, look_at
from faceparts_pipeline.rig import Rig

DEFAULT_UP = (0.0, 1.0, 0.0)
DEFAULT_FRONT = (0.0, 0.0, 1.0)
# the head's height (crown to chin) over its widest breadth; an adult head is ~1.4-1.5
_HEIGHT_OVER_WIDTH = 1.45
_BANDS = 120  # horizontal slices the width profile is measured in


@dataclass(frozen=True)
class HeadFrame:
    """A head's centre, size (crown-to-chin height, in the avatar's units) and unit up / front axes."""

    centre: np.ndarray  # (3,)
    size: float
    up: np.ndarray  # (3,)
    front: np.ndarray  # (3,)

    @property
    def left(self) -> np.ndarray:
        """The avatar's own left (``up x front``; +x for a y-up, +z-facing head)."""
        return np.cross(self.up, self.front)


def _axes(up: Sequence[float], front: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    up_v = np.asarray(up, dtype=np.float64)
    front_v = np.asarray(front, dtype=np.float64)
    if up_v.shape != (3,) or front_v.shape != (3,) or not np.linalg.norm(up_v) or not np.linalg.norm(front_v):
        raise ValueError(f"render parameters 'up' / 'front': expected two non-zero 3-vectors, found {up!r}, {front!r}")
    up_v = up_v / np.linalg.norm(up_v)
    front_v = front_v - up_v * (front_v @ up_v)
    if np.linalg.norm(front_v) < 1e-6:
        raise ValueError(f"render parameters 'up' / 'front': expected non-parallel vectors, found {up!r}, {front!r}")
    return up_v, front_v / np.linalg.norm(front_v)


def head_frame_of_points(
    points: np.ndarray, up: Sequence[float] = DEFAULT_UP, front: Sequence[float] = DEFAULT_FRONT
) -> HeadFrame:
    """Measure the head on a point set (mesh vertices or Gaussian centres) that may include neck and shoulders.

    Going down from the crown, the head widens to its widest breadth and narrows into the neck
    (then widens again at the shoulders): the head's breadth is the widest slice above the first
    slice narrower than 80% of it, and its height a fixed multiple of that breadth.
    """
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) < 4:
        raise ValueError(f"framing a head needs at least 4 points, found {len(pts)}")
    up_v, front_v = _axes(up, front)
    left_v = np.cross(up_v, front_v)
    h, lx, fz = pts @ up_v, pts @ left_v, pts @ front_v
    low, top = np.percentile(h, [0.5, 99.9])  # robust to a few stray Gaussians of a capture
    span = max(top - low, 1e-12)
    edges = top - span * np.arange(_BANDS + 1) / _BANDS
    widest, widest_at = 0.0, 0
    for band in range(_BANDS):
        inside = (h <= edges[band]) & (h > edges[band + 1])
        if inside.sum() < 3:
            continue
        width = float(np.subtract(*np.percentile(lx[inside], [98, 2])))
        if width > widest:
            widest, widest_at = width, band
        elif width < 0.8 * widest and band > widest_at:
            break  # the neck
    size = min(_HEIGHT_OVER_WIDTH * widest, span) if widest > 0 else span
    head = h >= top - size
    centre_h = top - 0.5 * size
    centre = centre_h * up_v + np.median(lx[head]) * left_v + np.median(fz[head]) * front_v
    return HeadFrame(centre=centre, size=float(size), up=up_v, front=front_v)


def head_frame(
    rig: Rig | None,
    table: pd.DataFrame | None = None,
    up: Sequence[float] | None = None,
    front: Sequence[float] | None = None,
) -> HeadFrame:
    """The head frame of an avatar: from its rig's neutral mesh, else from its (global) Gaussian centres."""
    up, front = up or DEFAULT_UP, front or DEFAULT_FRONT
    if rig is not None:
        return head_frame_of_points(rig.vertices_at(rig.neutral_timestep), up, front)
    if table is None:
        raise ValueError("framing a head needs a rig or the avatar's Gaussians")
    return head_frame_of_points(table[gt.POSITION].to_numpy(np.float64), up, front)


def framed_camera(
    frame: HeadFrame,
    yaw_deg: float,
    pitch_deg: float = 0.0,
    distance: float = 3.2,
    size: int | tuple[int, int] = 512,
    fov_deg: float = 30.0,
) -> Camera:
    """A camera ``distance`` head sizes from the head's centre: yaw 0 faces the face, 90 the avatar's left side."""
    width, height = (size, size) if isinstance(size, int) else size
    yaw, pitch = np.deg2rad(yaw_deg), np.deg2rad(pitch_deg)
    direction = np.cos(pitch) * (np.sin(yaw) * frame.left + np.cos(yaw) * frame.front) + np.sin(pitch) * frame.up
    eye = frame.centre + distance * frame.size * direction
    focal = 0.5 * height / np.tan(0.5 * np.deg2rad(fov_deg))
    return Camera(width, height, focal, focal, width / 2.0, height / 2.0, look_at(eye, frame.centre, tuple(frame.up)))


def framed_views(
    frame: HeadFrame, views: Mapping[str, Sequence[float]], size: int, distance: float = 3.2, fov_deg: float = 30.0
) -> dict[str, Camera]:
    """Named cameras from ``{name: (yaw, pitch)}`` around one head frame."""
    return {
        name: framed_camera(frame, float(yaw), float(pitch), distance, size=size, fov_deg=fov_deg)
        for name, (yaw, pitch) in views.items()
    }


@dataclass(frozen=True)
class AnimationSettings:
    """``render.animation``: the camera of the animated pictures (the GIF's rate is the catalog's ``fps``)."""

    image_size: int = setting(256, ge=1)
    view: tuple[float, float] = setting((25.0, 5.0))  # yaw, pitch (degrees)


@dataclass(frozen=True)
class RenderSettings:
    """The ``render`` block (``parameters_render.yml``): the pictures' views round the head and their framing."""

    image_size: int = setting(288, ge=1)
    distance: float = setting(3.2, gt=0)  # camera distance in head sizes (crown to chin) from the head centre
    up: tuple[float, float, float] | None = setting(None)  # the avatars' up axis; None: +y
    front: tuple[float, float, float] | None = setting(None)  # the direction the face looks; None: +z
    views: dict[str, tuple[float, float]] = setting(
        {"front": (0.0, 0.0), "three_quarter": (40.0, 5.0), "side": (90.0, 0.0)},
        check=bool,
        expected="{name: [yaw, pitch]}, at least one",
    )
    sheet_timesteps: int = setting(4, ge=1)  # spread over the rig's sequence
    animation: AnimationSettings = setting(AnimationSettings())


def render_settings(params: Mapping[str, Any] | RenderSettings | None) -> RenderSettings:
    """The ``render`` block as :class:`RenderSettings` (settings already parsed pass through)."""
    if isinstance(params, RenderSettings):
        return params
    return from_mapping(RenderSettings, params, "parameters_render.yml", "render")


def cameras_from_params(
    rig: Rig | None, table: pd.DataFrame | None, params: Mapping[str, Any] | RenderSettings
) -> dict[str, Camera]:
    """The named views of the ``render`` settings (``views``, ``distance`` in head sizes, ``up`` / ``front``)."""
    settings = render_settings(params)
    frame = head_frame(rig, table, settings.up, settings.front)
    return framed_views(frame, settings.views, settings.image_size, settings.distance)


def animation_camera(rig: Rig | None, table: pd.DataFrame | None, params: Mapping[str, Any] | RenderSettings) -> Camera:
    """The camera of the ``render`` settings' ``animation`` (``view: [yaw, pitch]``, ``image_size``)."""
    settings = render_settings(params)
    frame = head_frame(rig, table, settings.up, settings.front)
    yaw, pitch = settings.animation.view
    return framed_camera(frame, yaw, pitch, settings.distance, size=settings.animation.image_size)
