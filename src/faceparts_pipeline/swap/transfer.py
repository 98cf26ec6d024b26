"""Merging a segment into a target avatar, triangle by triangle (paper: "Face Swap", appendix).

A segment keeps its triangle-local parameters and binding; appended to a target with the same
mesh topology it is automatically aligned with the target's face and animates with its rig.
Per receiving triangle T, ``replacement`` drops the target's own Gaussians of T when more than
``n`` segment Gaussians land there; ``overlap`` keeps them with activated opacity times ``o``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import face_frames
from faceparts_pipeline.rig import Rig

STRATEGIES = ("replacement", "overlap")
_MIN_OPACITY = 1e-6  # o = 0 would need a logit of -inf; this is invisible and finite


@dataclass(frozen=True)
class TransferResult:
    merged: pd.DataFrame  # the edited avatar, triangle-local, target Gaussians first
    changes: pd.DataFrame  # per receiving triangle: added, target before, removed, dimmed
    transferred: np.ndarray  # row indices of the transferred Gaussians in ``merged``
    kept: np.ndarray | None = None  # (len(target),) bool: the target's Gaussians still in ``merged`` (its first rows)


def check_topology(source: Rig | None, target: Rig | None, source_id: str, target_id: str) -> None:
    """Refuse plain 3DGS avatars and avatars whose meshes differ: a binding only means something on the same faces."""
    for avatar, rig in ((source_id, source), (target_id, target)):
        if rig is None:
            raise AvatarInputError(
                avatar,
                "binding_0",
                "a rigged avatar (GaussianAvatars point_cloud.ply with binding_0 and its rig): "
                "a plain 3DGS capture can be segmented but not transplanted to or from",
            )
    if source.faces.shape != target.faces.shape or not np.array_equal(source.faces, target.faces):
        raise AvatarInputError(
            f"{source_id} -> {target_id}",
            "faces",
            f"expected the same mesh topology; {source_id} has {source.num_faces} faces / {source.num_vertices} vertices, "
            f"{target_id} has {target.num_faces} faces / {target.num_vertices} vertices",
        )


def _pad_sh(table: pd.DataFrame, degree: int) -> pd.DataFrame:
    """The table at a higher SH degree, new coefficients zero (channel-major layout kept)."""
    own = gt.sh_degree_of(table)
    if own == degree:
        return table
    n, old, new = len(table), (own + 1) ** 2 - 1, (degree + 1) ** 2 - 1
    rest = np.zeros((n, 3, new), dtype=np.float32)
    if old:
        rest[:, :, :old] = table[gt.rest_columns(own)].to_numpy().reshape(n, 3, old)
    columns = {c: table[c].to_numpy() for c in table.columns if not c.startswith("f_rest_")}
    columns.update({f"f_rest_{i}": rest.reshape(n, 3 * new)[:, i] for i in range(3 * new)})
    return gt.make_table(columns, avatar_id=table.attrs.get(gt.ATTR_AVATAR, ""), sh_degree=degree)


def merge_segment(
    target: pd.DataFrame, segment: pd.DataFrame, strategy: str = "replacement", n: int = 0, o: float = 0.5
) -> TransferResult:
    """Merge ``segment`` (local, bound) into ``target`` (local, bound) with one of the strategies."""
    source = segment.attrs.get(gt.ATTR_AVATAR, "segment")
    for name, table in (("target", target), ("segment", segment)):
        if gt.BINDING not in table.columns:
            raise AvatarInputError(
                table.attrs.get(gt.ATTR_SOURCE) or name, "binding_0", "a transfer needs rigged avatars (binding_0)"
            )
    if strategy not in STRATEGIES:
        raise ValueError(f"swap parameter 'strategy': expected one of {STRATEGIES}, found {strategy!r}")
    if strategy == "replacement" and (int(n) != n or n < 0):
        raise ValueError(f"swap parameter 'n': expected a non-negative integer, found {n!r}")
    if strategy == "overlap" and not 0.0 <= o <= 1.0:
        raise ValueError(f"swap parameter 'o': expected a number in [0, 1], found {o!r}")
    degree = max(gt.sh_degree_of(target), gt.sh_degree_of(segment))
    tgt, seg = _pad_sh(target, degree), _pad_sh(segment, degree)
    columns = gt.table_columns(degree, True)
    tgt, seg = tgt[columns].copy(), seg[columns].copy()

    seg_faces, seg_counts = np.unique(seg[gt.BINDING].to_numpy(), return_counts=True)
    tgt_binding = tgt[gt.BINDING].to_numpy()
    receiving = np.isin(tgt_binding, seg_faces)
    kept = np.ones(len(tgt), dtype=bool)
    before = pd.Series(tgt_binding[receiving]).value_counts()
    removed = dimmed = pd.Series(dtype="int64")
    if strategy == "replacement":
        crowded = seg_faces[seg_counts > n]
        drop = np.isin(tgt_binding, crowded)
        removed = pd.Series(tgt_binding[drop]).value_counts()
        tgt, kept = tgt[~drop], ~drop
    else:
        alpha = gt.opacity_of(tgt.loc[receiving])
        scaled = np.clip(alpha * o, _MIN_OPACITY, 1 - _MIN_OPACITY)
        tgt.loc[receiving, gt.OPACITY] = np.log(scaled / (1 - scaled)).astype(np.float32)
        dimmed = before
    merged = pd.concat([tgt, seg], ignore_index=True)
    merged = merged.astype({c: np.float32 for c in gt.float_columns(degree)} | {gt.BINDING: np.int32})
    merged.attrs = {
        gt.ATTR_AVATAR: target.attrs.get(gt.ATTR_AVATAR, ""),
        gt.ATTR_SH_DEGREE: degree,
        gt.ATTR_CHECKSUM: "",
        gt.ATTR_SOURCE: "",
        gt.ATTR_FRAME: "local",
        "transferred_from": source,
    }
    changes = pd.DataFrame({"face": seg_faces.astype(np.int64), "added": seg_counts.astype(np.int64)})
    changes["target_before"] = changes["face"].map(before).fillna(0).astype(np.int64)
    changes["removed"] = changes["face"].map(removed).fillna(0).astype(np.int64)
    changes["dimmed"] = changes["face"].map(dimmed).fillna(0).astype(np.int64)
    changes["strategy"] = strategy
    transferred = np.arange(len(tgt), len(merged))
    return TransferResult(merged, changes, transferred, kept)


def transplant_rig(source: Rig, target: Rig, faces: np.ndarray) -> Rig:
    """Hair transplant (appendix): move the target mesh under ``faces`` to the source's shape.

    Each affected vertex's offset between the two neutral meshes is expressed in the frame of one
    of its faces on the target, and re-applied in that face's frame at every timestep, so the
    reshaped region still follows the target's pose and expression.
    """
    faces = np.unique(np.asarray(faces))
    tri = target.faces[faces]
    vertices = np.unique(tri)
    owner = np.empty(target.num_vertices, dtype=np.int64)
    owner[tri.ravel()] = np.repeat(faces, 3)  # any face of the region that uses the vertex
    owner = owner[vertices]
    neutral = face_frames(target.vertices_at(target.neutral_timestep), target.faces[owner])
    delta = (
        source.vertices_at(source.neutral_timestep)[vertices].astype(np.float64)
        - target.vertices_at(target.neutral_timestep)[vertices]
    )
    local = np.einsum("nji,nj->ni", neutral.rotations, delta) / neutral.scales[:, None]
    moved = target.vertices.astype(np.float64).copy()
    for t in range(target.num_timesteps):
        frames = face_frames(target.vertices_at(t), target.faces[owner])
        moved[t, vertices] += frames.scales[:, None] * np.einsum("nij,nj->ni", frames.rotations, local)
    return Rig(
        faces=target.faces,
        vertices=moved.astype(np.float32),
        regions=dict(target.regions),
        neutral_timestep=target.neutral_timestep,
    )


def same_region_fraction(binding: np.ndarray, source_labels: np.ndarray, target_labels: np.ndarray) -> float:
    """Share of transferred Gaussians whose face lies in the same region on the target as on the source, each head's
    regions found from its own landmarks: a part lands where it sat on the source, however far past its zone it grows."""
    binding = np.asarray(binding, dtype=np.int64)
    if not len(binding):
        return 0.0
    return float((np.asarray(source_labels, dtype=object)[binding] == np.asarray(target_labels, dtype=object)[binding]).mean())


def landing_fraction(binding: np.ndarray, rig: Rig, regions: list[str]) -> float:
    """Share of transferred Gaussians bound to a face of the expected target regions."""
    expected = np.concatenate([rig.regions.get(r, np.empty(0, np.int64)) for r in regions]) if regions else np.empty(0)
    return float(np.isin(binding, expected).mean()) if len(binding) else 0.0
