"""The rig: a triangle mesh whose vertices move over timesteps, with named regions of faces.

Demo avatars and (converted) FLAME avatars both end up as a :class:`Rig`. On disk a rig is one
``rig.npz`` (:mod:`faceparts_pipeline.formats.rig_npz`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceparts_pipeline.errors import AvatarInputError

REGION_PREFIX = "region__"  # rig.npz: one region__<name> array of face indices per region


@dataclass(frozen=True)
class Rig:
    """A deforming triangle mesh: ``vertices[t]`` is the mesh at timestep ``t``."""

    faces: np.ndarray  # (F, 3) int64
    vertices: np.ndarray  # (T, V, 3) float32
    regions: dict[str, np.ndarray] = field(default_factory=dict)  # name -> face indices
    neutral_timestep: int = 0

    @property
    def num_faces(self) -> int:
        return int(self.faces.shape[0])

    @property
    def num_vertices(self) -> int:
        return int(self.vertices.shape[1])

    @property
    def num_timesteps(self) -> int:
        return int(self.vertices.shape[0])

    def vertices_at(self, timestep: int) -> np.ndarray:
        """Vertex positions ``(V, 3)`` at one timestep."""
        if not 0 <= timestep < self.num_timesteps:
            raise IndexError(f"timestep {timestep} outside 0..{self.num_timesteps - 1}")
        return self.vertices[timestep]

    def face_region_labels(self, unassigned: str = "") -> np.ndarray:
        """One region name per face (the last region listing a face wins)."""
        labels = np.full(self.num_faces, unassigned, dtype=object)
        for name, faces in self.regions.items():
            labels[faces] = name
        return labels


def validate_rig(rig: Rig, source: str | Path | None = None) -> Rig:
    """Check shapes, index ranges and finiteness; raise naming the field that is wrong."""
    faces, vertices = np.asarray(rig.faces), np.asarray(rig.vertices)
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.dtype.kind not in "iu":
        raise AvatarInputError(source, "faces", f"expected integer array of shape (F, 3), found {faces.dtype} {faces.shape}")
    if vertices.ndim != 3 or vertices.shape[2] != 3 or vertices.dtype.kind != "f":
        raise AvatarInputError(
            source, "vertices", f"expected float array of shape (T, V, 3), found {vertices.dtype} {vertices.shape}"
        )
    if vertices.shape[0] < 1:
        raise AvatarInputError(source, "vertices", "expected at least one timestep")
    if faces.size and (faces.min() < 0 or faces.max() >= vertices.shape[1]):
        raise AvatarInputError(source, "faces", f"expected vertex indices in 0..{vertices.shape[1] - 1}")
    if not np.isfinite(vertices).all():
        raise AvatarInputError(source, "vertices", "expected finite values, found NaN/inf")
    if not 0 <= rig.neutral_timestep < vertices.shape[0]:
        raise AvatarInputError(source, "neutral_timestep", f"expected 0..{vertices.shape[0] - 1}, found {rig.neutral_timestep}")
    for name, values in rig.regions.items():
        region = np.asarray(values)
        if (
            region.ndim != 1
            or region.dtype.kind not in "iu"
            or (region.size and (region.min() < 0 or region.max() >= len(faces)))
        ):
            raise AvatarInputError(source, f"{REGION_PREFIX}{name}", f"expected face indices in 0..{len(faces) - 1}")
    return rig
