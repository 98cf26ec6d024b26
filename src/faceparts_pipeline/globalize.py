"""Triangle-local <-> global Gaussians (docs/architecture.md, "Avatar representation": GaussianAvatars' convention).

Each face at a timestep has a frame: centre ``c``, rotation ``R = [a0|a1|a2]`` and scale ``k``.
Local -> global: ``mu' = k R mu + c``, ``scale' = exp(s) k``, ``q' = q_R (x) normalize(q)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.rig import Rig


@dataclass(frozen=True)
class FaceFrames:
    """Per-face frames of a mesh at one timestep (float64)."""

    centers: np.ndarray  # (F, 3)
    rotations: np.ndarray  # (F, 3, 3), columns a0, a1 (normal), a2
    scales: np.ndarray  # (F,)


def face_frames(vertices: np.ndarray, faces: np.ndarray) -> FaceFrames:
    """Frames of every face of a mesh, exactly as GaussianAvatars computes them."""
    v = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    v0, v1, v2 = v[:, 0], v[:, 1], v[:, 2]
    e1, e2 = v1 - v0, v2 - v0
    with np.errstate(invalid="ignore", divide="ignore"):
        a0 = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
        a1 = np.cross(a0, e2)
        a1 /= np.linalg.norm(a1, axis=1, keepdims=True)
        a2 = -np.cross(a1, a0)
        a2 /= np.linalg.norm(a2, axis=1, keepdims=True)
    rotations = np.stack([a0, a1, a2], axis=2)
    scales = (np.linalg.norm(e1, axis=1) + np.abs(np.einsum("ij,ij->i", a2, e2))) / 2.0
    return FaceFrames(centers=v.mean(axis=1), rotations=rotations, scales=scales)


def _frames_for(table: pd.DataFrame, rig: Rig, timestep: int) -> tuple[np.ndarray, FaceFrames]:
    source = table.attrs.get(gt.ATTR_SOURCE) or None
    if gt.BINDING not in table.columns:
        raise AvatarInputError(source, "binding_0", "expected a rigged avatar (binding_0) to use a rig")
    binding = table[gt.BINDING].to_numpy().astype(np.int64)
    if len(binding) and (binding.min() < 0 or binding.max() >= rig.num_faces):
        bad = int(np.argmax((binding < 0) | (binding >= rig.num_faces)))
        raise AvatarInputError(
            source,
            "binding_0",
            f"expected face indices in 0..{rig.num_faces - 1} (the rig's faces), found {binding[bad]} at vertex {bad}",
        )
    used = np.unique(binding)
    frames = face_frames(rig.vertices_at(timestep), rig.faces[used])
    if not (np.isfinite(frames.rotations).all() and (frames.scales > 0).all()):
        bad = used[np.argmax(~np.isfinite(frames.rotations).all(axis=(1, 2)) | ~(frames.scales > 0))]
        raise AvatarInputError(
            source, "binding_0", f"Gaussians are bound to face {bad}, which is degenerate at timestep {timestep}"
        )
    lookup = np.searchsorted(used, binding)
    return lookup, FaceFrames(frames.centers[lookup], frames.rotations[lookup], frames.scales[lookup])


def _quats(table: pd.DataFrame) -> Rotation:
    return Rotation.from_quat(table[gt.ROTATION].to_numpy(dtype=np.float64), scalar_first=True)


def _replace(
    table: pd.DataFrame, xyz: np.ndarray, log_scale: np.ndarray, quat: Rotation, frame: str, timestep: int | None
) -> pd.DataFrame:
    out = table.copy()
    out[gt.POSITION] = xyz.astype(np.float32)
    out[gt.SCALE] = log_scale.astype(np.float32)
    q = quat.as_quat(scalar_first=True, canonical=False)
    out[gt.ROTATION] = q.astype(np.float32)
    return gt.with_attrs(out, table, **{gt.ATTR_FRAME: frame, "timestep": timestep})


def globalize(table: pd.DataFrame, rig: Rig | None, timestep: int) -> pd.DataFrame:
    """Triangle-local Gaussians -> global ones at ``timestep``; plain 3DGS input is returned as is."""
    if gt.BINDING not in table.columns:
        return gt.with_attrs(table.copy(), table, **{gt.ATTR_FRAME: "global", "timestep": None})
    if rig is None:
        raise AvatarInputError(table.attrs.get(gt.ATTR_SOURCE), "binding_0", "a rigged avatar needs its rig to globalize")
    _, frames = _frames_for(table, rig, timestep)
    mu = table[gt.POSITION].to_numpy(dtype=np.float64)
    xyz = frames.scales[:, None] * np.einsum("nij,nj->ni", frames.rotations, mu) + frames.centers
    log_scale = table[gt.SCALE].to_numpy(dtype=np.float64) + np.log(frames.scales)[:, None]
    quat = Rotation.from_matrix(frames.rotations) * _quats(table)
    return _replace(table, xyz, log_scale, quat, "global", timestep)


def localize(table: pd.DataFrame, rig: Rig, timestep: int) -> pd.DataFrame:
    """Exact inverse of :func:`globalize`: global Gaussians with a binding -> triangle-local."""
    _, frames = _frames_for(table, rig, timestep)
    xyz = table[gt.POSITION].to_numpy(dtype=np.float64)
    mu = np.einsum("nji,nj->ni", frames.rotations, xyz - frames.centers) / frames.scales[:, None]
    log_scale = table[gt.SCALE].to_numpy(dtype=np.float64) - np.log(frames.scales)[:, None]
    quat = Rotation.from_matrix(frames.rotations).inv() * _quats(table)
    return _replace(table, mu, log_scale, quat, "local", None)


def standard_3dgs(table: pd.DataFrame, rig: Rig | None, timestep: int, rows: np.ndarray | None = None) -> pd.DataFrame:
    """``rows`` of an avatar (all by default) as a standard 3DGS table at ``timestep``: global, no binding.

    What the segment pipeline writes per segment and the swap pipeline as ``global.ply``: any splat tool
    (SuperSplat, PlayCanvas's splat-transform) reads it once written with
    :func:`~faceparts_pipeline.formats.gaussian_ply.write_gaussian_ply`.
    """
    part = table if rows is None else gt.with_attrs(table.iloc[np.asarray(rows)].reset_index(drop=True), table)
    world = globalize(part, rig, timestep).drop(columns=[gt.BINDING], errors="ignore")
    world.attrs = {**part.attrs, gt.ATTR_FRAME: "global", "timestep": timestep}
    return world
