"""Lift 2D landmarks onto the head: the mesh triangle under each (rigs) or the nearest visible Gaussian (plain captures).

A :class:`Surface` is what regions are grown over: the neutral mesh's faces (centroids, normals,
ray casting with trimesh / Embree) for a rigged avatar, the Gaussian centres (a coarse z-buffer of
centres for visibility) for a plain 3DGS capture. :func:`lift_landmarks` casts every landmark of
every view onto it and keeps, per landmark, the hit that other views agree with and whose surface
faces its camera most (the most frontal view).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import trimesh
from scipy.ndimage import minimum_filter

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.regions.landmarks import NUM_LANDMARKS, LandmarkView
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.framing import HeadFrame
from faceparts_pipeline.rig import Rig

_ZBUFFER_CELL = 4  # pixels per z-buffer cell of a plain capture's Gaussian centres
_OCCLUDER_OPACITY = 0.2  # Gaussians fainter than this do not hide what is behind them
_SNAP_PIXELS = 6.0  # a landmark lifts onto a visible Gaussian at most this far away on screen


def camera_rays(camera: Camera, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-space origins and unit directions of the rays through pixel positions ``(N, 2)``."""
    rot = camera.world_to_camera[:3, :3]
    local = np.stack(
        [(pixels[:, 0] - camera.cx) / camera.fx, (pixels[:, 1] - camera.cy) / camera.fy, np.ones(len(pixels))], axis=1
    )
    directions = local @ rot  # R^T applied to each row
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return np.broadcast_to(camera.position, directions.shape).copy(), directions


@dataclass(frozen=True)
class Surface:
    """The elements regions are made of: mesh faces (``kind="face"``) or Gaussians (``kind="gaussian"``)."""

    kind: str
    points: np.ndarray  # (N, 3) face centroids / Gaussian centres on the neutral head
    normals: np.ndarray  # (N, 3) face normals, or directions out of the head's centre for Gaussians
    frame: HeadFrame
    mesh: trimesh.Trimesh | None = None
    occluder: np.ndarray | None = None  # (N,) bool: Gaussians opaque enough to hide others

    def __len__(self) -> int:
        return len(self.points)

    def visible(self, camera: Camera) -> np.ndarray:
        """Which elements the camera sees (not hidden behind another part of the head)."""
        if self.mesh is not None:
            origins, directions = camera_rays(camera, camera.project(self.points)[0])
            first = self.mesh.ray.intersects_first(origins, directions)
            seen = first == np.arange(len(self.points))
            other = (first >= 0) & ~seen
            if other.any():  # a ray through an edge may report the neighbour at the same depth
                hit = self.points[first[other]]
                own = np.linalg.norm(self.points[other] - camera.position, axis=1)
                seen[other] = np.linalg.norm(hit - camera.position, axis=1) >= own - 1e-3 * self.frame.size
            return seen
        pixels, depth = camera.project(self.points)
        cell = np.floor(pixels / _ZBUFFER_CELL).astype(np.int64)
        width, height = -(-camera.width // _ZBUFFER_CELL), -(-camera.height // _ZBUFFER_CELL)
        inside = (depth > 0) & (cell[:, 0] >= 0) & (cell[:, 0] < width) & (cell[:, 1] >= 0) & (cell[:, 1] < height)
        key = cell[:, 1] * width + cell[:, 0]
        nearest = np.full(width * height, np.inf)
        blocking = inside & self.occluder
        np.minimum.at(nearest, key[blocking], depth[blocking])
        # sparse centres leave holes between them: each occluder covers its neighbouring cells too
        nearest = minimum_filter(nearest.reshape(height, width), size=3, mode="nearest").reshape(-1)
        seen = np.zeros(len(self.points), dtype=bool)
        seen[inside] = depth[inside] <= nearest[key[inside]] + 0.03 * self.frame.size
        return seen

    def facing(self, camera: Camera, ids: np.ndarray) -> np.ndarray:
        """How squarely elements face the camera (|cos| of normal and line of sight, 0..1)."""
        sight = camera.position - self.points[ids]
        sight /= np.linalg.norm(sight, axis=1, keepdims=True)
        return np.abs(np.einsum("ij,ij->i", sight, self.normals[ids]))

    def cast(self, camera: Camera, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The element under each pixel (-1 where none) and the 3D point there."""
        points = np.full((len(pixels), 3), np.nan)
        if self.mesh is not None:
            origins, directions = camera_rays(camera, pixels)
            faces, rays, locations = self.mesh.ray.intersects_id(origins, directions, multiple_hits=False, return_locations=True)
            ids = np.full(len(pixels), -1, dtype=np.int64)
            ids[rays] = faces
            points[rays] = locations
            return ids, points
        seen = np.flatnonzero(self.visible(camera) & self.occluder)
        ids = np.full(len(pixels), -1, dtype=np.int64)
        if len(seen):
            from scipy.spatial import cKDTree  # noqa: PLC0415

            distance, nearest = cKDTree(camera.project(self.points[seen])[0]).query(pixels)
            close = distance <= _SNAP_PIXELS
            ids[close] = seen[nearest[close]]
            points[close] = self.points[ids[close]]
        return ids, points


def appearance(surface: Surface, cameras: Sequence[Camera], images: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """What each element looks like (RGB 0..1, NaN where no view sees it), from the view that faces it most
    squarely, and which elements any view sees."""
    colours = np.full((len(surface), 3), np.nan)
    best = np.full(len(surface), -1.0)
    for camera, image in zip(cameras, images, strict=True):
        seen = np.flatnonzero(surface.visible(camera))
        facing = surface.facing(camera, seen)
        better = facing > best[seen]
        ids = seen[better]
        pixels = np.round(camera.project(surface.points[ids])[0]).astype(np.int64)
        inside = (pixels[:, 0] >= 0) & (pixels[:, 0] < image.shape[1]) & (pixels[:, 1] >= 0) & (pixels[:, 1] < image.shape[0])
        ids, pixels = ids[inside], pixels[inside]
        colours[ids] = image[pixels[:, 1], pixels[:, 0], :3] / 255.0
        best[ids] = facing[better][inside]
    return colours, best >= 0


def mesh_surface(rig: Rig, frame: HeadFrame) -> Surface:
    """The rig's neutral mesh as a surface of faces (centroids, unit normals, an Embree ray caster when present)."""
    vertices = np.asarray(rig.vertices_at(rig.neutral_timestep), dtype=np.float64)
    mesh = trimesh.Trimesh(vertices, np.asarray(rig.faces), process=False, validate=False)
    normals = np.asarray(mesh.face_normals, dtype=np.float64)
    return Surface("face", vertices[rig.faces].mean(axis=1), normals, frame, mesh=mesh)


def gaussian_surface(table: pd.DataFrame, frame: HeadFrame) -> Surface:
    """Global Gaussians (a plain capture, or a rigged avatar already globalized) as a surface; normals point out
    of the head's centre."""
    if table.attrs.get(gt.ATTR_FRAME, "global") != "global":
        table = globalize(table, None, 0)
    points = table[gt.POSITION].to_numpy(np.float64)
    out = points - frame.centre
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)
    opacity = gt.opacity_of(table)
    return Surface("gaussian", points, out, frame, occluder=opacity > _OCCLUDER_OPACITY)


@dataclass(frozen=True)
class LiftedLandmarks:
    """The 478 MediaPipe landmarks on the neutral head: 3D point, element under it, the view it came from."""

    points: np.ndarray  # (478, 3), NaN where no view lifted it
    elements: np.ndarray  # (478,) face / Gaussian id, -1 where none
    view: np.ndarray  # (478,) index into ``views``, -1 where none
    views: tuple[str, ...]

    @property
    def valid(self) -> np.ndarray:
        return self.elements >= 0

    def table(self) -> pd.DataFrame:
        """One row per landmark (id, x, y, z, element, view name): parquet-friendly."""
        names = np.array([*self.views, ""], dtype=object)
        return pd.DataFrame(
            {
                "landmark": np.arange(len(self.points), dtype=np.int32),
                "x": self.points[:, 0],
                "y": self.points[:, 1],
                "z": self.points[:, 2],
                "element": self.elements.astype(np.int64),
                "view": names[self.view],
            }
        )


def lift_landmarks(surface: Surface, views: Sequence[LandmarkView], agree: float = 0.04) -> LiftedLandmarks:
    """Each landmark's hit in every view; keep the hit most other views agree with (within ``agree`` head
    sizes), then the one whose surface faces its camera most squarely."""
    n = NUM_LANDMARKS
    hits = np.full((len(views), n, 3), np.nan)
    ids = np.full((len(views), n), -1, dtype=np.int64)
    facing = np.full((len(views), n), -1.0)
    for v, view in enumerate(views):
        ids[v], hits[v] = surface.cast(view.camera, view.points[:n])
        ok = ids[v] >= 0
        facing[v, ok] = surface.facing(view.camera, ids[v, ok])
    ok = ids >= 0
    gap = np.linalg.norm(hits[:, None] - hits[None, :], axis=-1)  # (V, V, n), NaN where a view missed
    support = np.where(ok[:, None] & ok[None, :], gap <= agree * surface.frame.size, False).sum(axis=1) - 1
    score = np.where(ok, support + facing, -np.inf)  # support counts views, facing (0..1) breaks ties
    best = np.argmax(score, axis=0)
    chosen = ok[best, np.arange(n)]
    cols = np.arange(n)
    return LiftedLandmarks(
        points=np.where(chosen[:, None], hits[best, cols], np.nan),
        elements=np.where(chosen, ids[best, cols], -1),
        view=np.where(chosen, best, -1),
        views=tuple(view.name for view in views),
    )
