"""Style masks on the head: signed distances to landmark polygons on a chart of the face, with a soft, noisy edge.

The chart unrolls the head around a vertical axis (the head frame's ``up``, :data:`CHART_AXIS_BACK` head sizes
behind its centre, so that the throat under the chin still faces forward): ``u`` is the angle from the face's front
times :data:`CHART_RADIUS` and ``v`` the height, both in head sizes, so a polygon drawn between landmarks wraps
round the jaw to the ears as a beard does, and a point under the chin lies below the chin. Only the outer layer of
the allowed Gaussians counts (the inside of the mouth, the neck under the chin's shadow and the body under the
clothes are not the surface hair grows on).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.path import Path as PolygonPath

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.regions.landmarks import (
    FaceLandmarker,
    detect_landmarks,
    landmark_sets,
    region_cameras,
    render_neutral,
)
from faceparts_pipeline.regions.lift import gaussian_surface, lift_landmarks, mesh_surface
from faceparts_pipeline.render.framing import HeadFrame, framed_views, head_frame
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.testbed.catalogue import Polygon

CHART_AXIS_BACK = 0.25  # head sizes behind the head's centre: about the neck's axis
CHART_RADIUS = 0.65  # head sizes: about the face's distance from that axis, so chart distances on the face are surface ones
OUTER_CELL = 0.02  # head sizes: the chart cells the outer layer is measured in
OUTER_DEPTH = 0.035  # head sizes: how far below the outermost allowed Gaussian of its cell a Gaussian still counts


def chart(points: np.ndarray, frame: HeadFrame) -> np.ndarray:
    """``(N, 3)`` points -> ``(N, 2)`` chart coordinates ``(u, v)`` in head sizes (``u`` > 0 on the avatar's left)."""
    rel = np.asarray(points, dtype=np.float64) - (frame.centre - CHART_AXIS_BACK * frame.size * frame.front)
    x, y, z = rel @ frame.left, rel @ frame.up, rel @ frame.front
    return np.stack([np.arctan2(x, z) * CHART_RADIUS, y / frame.size], axis=1)


def radial(points: np.ndarray, frame: HeadFrame) -> np.ndarray:
    """Distance of each point from the chart's vertical axis, in head sizes."""
    rel = np.asarray(points, dtype=np.float64) - (frame.centre - CHART_AXIS_BACK * frame.size * frame.front)
    return np.hypot(rel @ frame.left, rel @ frame.front) / frame.size


def outward(points: np.ndarray, frame: HeadFrame) -> np.ndarray:
    """Unit horizontal directions away from the chart's axis."""
    rel = np.asarray(points, dtype=np.float64) - (frame.centre - CHART_AXIS_BACK * frame.size * frame.front)
    rel -= np.outer(rel @ frame.up, frame.up)
    return rel / np.maximum(np.linalg.norm(rel, axis=1, keepdims=True), 1e-12)


SEEN_FROM: dict[str, tuple[float, float]] = {  # yaw, pitch: the views a Gaussian must be in front in, in one at least
    "front": (0.0, 0.0),
    "left": (45.0, 0.0),
    "right": (-45.0, 0.0),
    "left_side": (90.0, 0.0),
    "right_side": (-90.0, 0.0),
    "below": (0.0, -40.0),
}


def seen_gaussians(placed: pd.DataFrame, frame: HeadFrame, size: int = 384) -> np.ndarray:
    """Which (global) Gaussians some view of :data:`SEEN_FROM` sees in front, by the regions stage's z-buffer of
    opaque Gaussian centres (:func:`faceparts_pipeline.regions.lift.gaussian_surface`)."""
    surface = gaussian_surface(placed, frame)
    seen = np.zeros(len(placed), dtype=bool)
    for camera in framed_views(frame, SEEN_FROM, size, 2.6).values():
        seen |= surface.visible(camera)
    return seen


def outer_layer(uv: np.ndarray, rho: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """The allowed points within :data:`OUTER_DEPTH` of the outermost allowed point of their chart cell."""
    cells = np.floor(uv / OUTER_CELL).astype(np.int64)
    _, key = np.unique(cells, axis=0, return_inverse=True)
    key = key.reshape(-1)
    top = np.full(key.max() + 1 if len(key) else 0, -np.inf)
    np.maximum.at(top, key[allowed], rho[allowed])
    return allowed & (rho >= top[key] - OUTER_DEPTH)


def symmetric_outline(landmarks: np.ndarray, frame: HeadFrame, tolerance: float = 0.03) -> np.ndarray:
    """The landmarks with the face oval's left/right pairs made mirror images where they disagree by more than
    ``tolerance`` head sizes: the member farther from the face's midplane wins. A strand of hair or a collar in front
    of the jaw pulls a mislifted outline point inwards onto the cheek, and a beard placed by it would follow."""
    points = np.array(landmarks, dtype=np.float64)
    chain = landmark_sets()["face_oval"][0]
    start = chain.index(10) if 10 in chain else 0
    chain = chain[start:] + chain[:start]  # from the forehead's top round to it: position k mirrors position -k
    midline = np.nanmedian(points[[10, 152, 1, 0, 17]] @ frame.left)
    for k in range(1, len(chain) // 2):
        a, b = chain[k], chain[-k]
        if not (np.isfinite(points[a]).all() and np.isfinite(points[b]).all()):
            continue
        side_a, side_b = points[a] @ frame.left - midline, points[b] @ frame.left - midline
        mirror_b = points[b] - 2 * side_b * frame.left
        if np.linalg.norm(points[a] - mirror_b) <= tolerance * frame.size:
            continue
        keep, other = (a, b) if abs(side_a) >= abs(side_b) else (b, a)
        side = points[keep] @ frame.left - midline
        points[other] = points[keep] - 2 * side * frame.left
    return points


def polygon_corners(polygon: Polygon, landmarks_uv: np.ndarray) -> np.ndarray:
    """The polygon's corners on the chart: each landmark moved ``du`` away from the midline and ``dv`` up."""
    corners = []
    for index, du, dv in polygon:
        u, v = landmarks_uv[int(index)]
        if not np.isfinite(u):
            raise ValueError(f"style polygon: landmark {index} was not found on this head")
        side = np.sign(u) if abs(u) > 0.01 else 1.0
        corners.append((u + side * du, v + dv))
    return np.asarray(corners, dtype=np.float64)


def signed_distance(uv: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance of each chart point to the polygon's boundary, negative inside."""
    a, b = corners, np.roll(corners, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("nkc,kc->nk", uv[:, None] - a[None], ab) / np.maximum((ab**2).sum(axis=1), 1e-18), 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    distance = np.linalg.norm(uv[:, None] - nearest, axis=2).min(axis=1)
    inside = PolygonPath(corners).contains_points(uv)
    return np.where(inside, -distance, distance)


def region_distance(
    uv: np.ndarray, polygons: tuple[Polygon, ...], holes: tuple[Polygon, ...], landmarks_uv: np.ndarray
) -> np.ndarray:
    """Signed distance to the union of ``polygons`` minus the union of ``holes`` (negative inside)."""
    inside = np.min([signed_distance(uv, polygon_corners(p, landmarks_uv)) for p in polygons], axis=0)
    for hole in holes:
        inside = np.maximum(inside, -signed_distance(uv, polygon_corners(hole, landmarks_uv)))
    return inside


def edge_probability(distance: np.ndarray, softness: float, noise: np.ndarray) -> np.ndarray:
    """How likely a Gaussian is hair: 1 deep inside, 0 far outside, a logistic falloff of width ``softness``
    across an edge shifted per Gaussian by ``noise`` (head sizes)."""
    return 1.0 / (1.0 + np.exp(np.clip((distance + noise) / max(softness, 1e-9), -60, 60)))


def find_face_landmarks(table: pd.DataFrame, rig: Rig | None, landmarker: FaceLandmarker | None = None) -> np.ndarray:
    """MediaPipe's 478 face landmarks on the neutral head, world space (NaN where no view lifted one), found and
    lifted exactly as the regions stage does (:mod:`faceparts_pipeline.regions`)."""
    rigged = gt.BINDING in table.columns
    frame = head_frame(rig if rigged else None, table)
    surface = mesh_surface(rig, frame) if rigged else gaussian_surface(table, frame)
    cameras = region_cameras(frame)
    images = render_neutral(table, rig if rigged else None, cameras)
    own = landmarker is None
    landmarker = landmarker or FaceLandmarker()
    try:
        found = detect_landmarks(images, cameras, landmarker)
    finally:
        if own:
            landmarker.close()
    if not found:
        raise ValueError(
            f"{table.attrs.get(gt.ATTR_AVATAR, 'avatar')}: MediaPipe found no face in any view, so no style can be placed"
        )
    return lift_landmarks(surface, found).points
