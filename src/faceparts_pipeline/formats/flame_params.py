"""``flame_param.npz``, GaussianAvatars' tracked FLAME parameters <-> :class:`FlameParams`, validated against the model.

With the avatar's bound PLY (``binding_0``, :mod:`~faceparts_pipeline.formats.gaussian_ply`) this is a
GaussianAvatars avatar; :mod:`faceparts_pipeline.flame` poses the FLAME model with it.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceparts_pipeline.errors import AvatarInputError

# key -> per-timestep width (None: not per timestep)
PER_TIMESTEP = {"expr": None, "rotation": 3, "neck_pose": 3, "jaw_pose": 3, "eyes_pose": 6, "translation": 3}
MAX_TIMESTEPS = 1_000_000


@dataclass(frozen=True)
class FlameParams:
    """One avatar's tracked FLAME parameters: identity shape, then per timestep expression, pose and translation."""

    shape: np.ndarray  # (S,)
    expr: np.ndarray  # (T, E)
    pose: np.ndarray  # (T, 5, 3): rotation (global), neck, jaw, left and right eye
    translation: np.ndarray  # (T, 3)
    static_offset: np.ndarray | None  # (V, 3)
    dynamic_offset: np.ndarray | None  # (T, V, 3)

    @property
    def num_timesteps(self) -> int:
        return int(self.expr.shape[0])

    @property
    def offset_vertices(self) -> int | None:
        """Vertex count the offsets were tracked with (FLAME 5023, with teeth 5143), if any."""
        offset = self.static_offset if self.static_offset is not None else self.dynamic_offset
        return None if offset is None else int(offset.shape[-2])


def _finite(source: str, key: str, value: np.ndarray) -> np.ndarray:
    if value.dtype.kind not in "fiu":
        raise AvatarInputError(source, key, f"expected numbers, found dtype {value.dtype}")
    value = value.astype(np.float64)
    if not np.isfinite(value).all():
        raise AvatarInputError(source, key, f"expected finite values, found {int((~np.isfinite(value)).sum())} NaN/inf")
    return value


def read_flame_params(data: bytes, source: str | Path, vertex_counts: tuple[int, ...], num_shape: int) -> FlameParams:
    """Parse ``flame_param.npz`` bytes; offsets must have one of ``vertex_counts`` (FLAME, FLAME + teeth)."""
    source = str(source)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            raw = {k: npz[k] for k in npz.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise AvatarInputError(source, "archive", f"expected a readable .npz file ({type(exc).__name__}: {exc})") from exc
    for key in ("shape", *PER_TIMESTEP):
        if key not in raw:
            raise AvatarInputError(source, key, f"missing array; flame_param.npz has shape, {', '.join(PER_TIMESTEP)}")
    shape = _finite(source, "shape", raw["shape"]).reshape(-1)
    if len(shape) > num_shape and np.abs(shape[num_shape:]).max() > 0:
        raise AvatarInputError(source, "shape", f"expected at most {num_shape} coefficients (the model's), found {len(shape)}")
    shape = shape[:num_shape]
    expr = _finite(source, "expr", raw["expr"])
    if expr.ndim != 2 or not 0 < expr.shape[0] <= MAX_TIMESTEPS or expr.shape[1] > 100:
        raise AvatarInputError(source, "expr", f"expected shape (T, <=100) with T >= 1, found {expr.shape}")
    t = expr.shape[0]
    per = {}
    for key, width in PER_TIMESTEP.items():
        if width is None:
            continue
        value = _finite(source, key, raw[key])
        if value.shape != (t, width):
            raise AvatarInputError(source, key, f"expected shape ({t}, {width}) (T from 'expr'), found {value.shape}")
        per[key] = value
    offsets = {}
    for key, lead in (("static_offset", 1), ("dynamic_offset", t)):
        if key not in raw:
            offsets[key] = None
            continue
        value = _finite(source, key, raw[key])
        if value.ndim != 3 or value.shape[0] != lead or value.shape[1] not in vertex_counts or value.shape[2] != 3:
            counts = " or ".join(str(c) for c in vertex_counts)
            expected = f"expected shape ({lead}, {counts}, 3) (the model's vertices), found {value.shape}"
            raise AvatarInputError(source, key, expected)
        offsets[key] = value
    counts = {v.shape[1] for v in offsets.values() if v is not None}
    if len(counts) > 1:
        raise AvatarInputError(source, "dynamic_offset", f"expected the vertex count of static_offset, found {sorted(counts)}")
    pose = np.stack(
        [per["rotation"], per["neck_pose"], per["jaw_pose"], per["eyes_pose"][:, :3], per["eyes_pose"][:, 3:]], axis=1
    )
    static = offsets["static_offset"]
    return FlameParams(shape, expr, pose, per["translation"], None if static is None else static[0], offsets["dynamic_offset"])


def write_flame_params(params: FlameParams) -> bytes:
    """``flame_param.npz`` bytes in GaussianAvatars' keys (float64 as held, so reading gives back the same arrays)."""
    pose = np.asarray(params.pose, dtype=np.float64)
    arrays = {
        "shape": np.asarray(params.shape, dtype=np.float64),
        "expr": np.asarray(params.expr, dtype=np.float64),
        "rotation": pose[:, 0],
        "neck_pose": pose[:, 1],
        "jaw_pose": pose[:, 2],
        "eyes_pose": np.concatenate([pose[:, 3], pose[:, 4]], axis=1),
        "translation": np.asarray(params.translation, dtype=np.float64),
    }
    if params.static_offset is not None:
        arrays["static_offset"] = np.asarray(params.static_offset, dtype=np.float64)[None]
    if params.dynamic_offset is not None:
        arrays["dynamic_offset"] = np.asarray(params.dynamic_offset, dtype=np.float64)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()
