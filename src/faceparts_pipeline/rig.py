"""The rig: a triangle mesh whose vertices move over timesteps, with named regions of faces.

Demo avatars and (converted) FLAME avatars both end up as a :class:`Rig`. On disk a rig is one
``rig.npz`` with ``faces (F,3)``, ``vertices (T,V,3)``, ``neutral_timestep`` and one
``region__<name>`` array of face indices per region.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceparts_pipeline.errors import AvatarInputError

_REGION_PREFIX = "region__"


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
            raise AvatarInputError(source, f"{_REGION_PREFIX}{name}", f"expected face indices in 0..{len(faces) - 1}")
    return rig


def rig_to_bytes(rig: Rig) -> bytes:
    """Serialise a rig as an ``.npz`` archive (compressed)."""
    validate_rig(rig)
    arrays = {
        "faces": np.asarray(rig.faces, dtype=np.int32),
        "vertices": np.asarray(rig.vertices, dtype=np.float32),
        "neutral_timestep": np.asarray(rig.neutral_timestep, dtype=np.int64),
    }
    arrays.update({f"{_REGION_PREFIX}{k}": np.asarray(v, dtype=np.int32) for k, v in rig.regions.items()})
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def rig_from_bytes(data: bytes, source: str | Path) -> Rig:
    """Parse and validate a ``rig.npz``; errors name the file and the array."""
    try:
        archive = np.load(io.BytesIO(data), allow_pickle=False)
        arrays = {k: archive[k] for k in archive.files}
    except Exception as exc:  # zipfile / numpy raise many types on corrupt archives
        raise AvatarInputError(source, "archive", f"expected a readable .npz rig archive ({type(exc).__name__}: {exc})") from exc
    for key in ("faces", "vertices"):
        if key not in arrays:
            raise AvatarInputError(source, key, "missing array (a rig needs 'faces' and 'vertices')")
    neutral = arrays.get("neutral_timestep", np.asarray(0))
    if neutral.shape != () or neutral.dtype.kind not in "iu":
        raise AvatarInputError(source, "neutral_timestep", f"expected an integer scalar, found {neutral.dtype} {neutral.shape}")
    rig = Rig(
        faces=arrays["faces"].astype(np.int64) if arrays["faces"].dtype.kind in "iu" else arrays["faces"],
        vertices=arrays["vertices"],
        regions={
            k[len(_REGION_PREFIX) :]: v.astype(np.int64) if v.dtype.kind in "iu" else v
            for k, v in arrays.items()
            if k.startswith(_REGION_PREFIX)
        },
        neutral_timestep=int(neutral),
    )
    return validate_rig(rig, source)
