"""``read_lam``: a LAM avatar as the project's Gaussian table (triangle-local) and :class:`Rig`.

Gaussian ``i`` of ``offset.ply`` sits on ``skin.glb`` vertex ``i`` (world position = vertex + offset;
``vertex_order.json`` is not needed). Each Gaussian is bound to the largest triangle around its vertex
and stored triangle-local at the neutral timestep, like any GaussianAvatars avatar, so that
``globalize(table, rig, 0)`` gives back LAM's own Gaussians. The rig's timesteps are the head mesh
posed by an ARKit clip (morph targets) and turned gently; timestep 0 is neutral.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.arkit_clip import ArkitClip
from faceparts_pipeline.formats.avatar_folder import find_lam, read_lam_files
from faceparts_pipeline.formats.gaussian_ply import read_gaussian_ply
from faceparts_pipeline.formats.gltf_mesh import HeadMesh, read_head_mesh
from faceparts_pipeline.formats.lam_archive import OFFSET, SKIN
from faceparts_pipeline.globalize import face_frames, localize
from faceparts_pipeline.lam.clip import clip_weights, head_turn, own_clip_weights, read_clip, turn_pivot
from faceparts_pipeline.rig import Rig, validate_rig

log = logging.getLogger(__name__)
CLIP_FILE = "arkit_clip.json"
DEFAULT_TIMESTEPS = 20


@dataclass(frozen=True)
class LamAvatar:
    """A parsed LAM archive: the head mesh, its Gaussians in world space (one per vertex) and their triangles."""

    source: str
    sha256: str
    mesh: HeadMesh
    gaussians: pd.DataFrame  # global, SH degree 0, f_dc already SH (converted from LAM's RGB)
    binding: np.ndarray  # (N,) the triangle each Gaussian is bound to (one around its vertex)


def _parse(source: str) -> LamAvatar:
    files = read_lam_files(source)
    skin_name, offset_name = (f"{files.source}/{files.members[k]}" for k in (SKIN, OFFSET))
    mesh = read_head_mesh(files.skin, skin_name)
    offsets = read_gaussian_ply(files.offset, offset_name)
    if len(offsets) != mesh.num_vertices:
        raise AvatarInputError(
            files.source,
            OFFSET,
            f"expected {mesh.num_vertices} Gaussians (one per {SKIN} vertex), found {len(offsets)} in {files.members[OFFSET]}",
        )
    if gt.sh_degree_of(offsets) != 0 or gt.BINDING in offsets.columns:
        raise AvatarInputError(offset_name, "f_rest_*", "expected LAM's offsets: SH degree 0 (RGB in f_dc_*), no binding_0")
    rgb = offsets[gt.F_DC].to_numpy(dtype=np.float64)
    if rgb.min() < -1e-3 or rgb.max() > 1 + 1e-3:
        raise AvatarInputError(
            offset_name, "f_dc_0..2", f"expected LAM's RGB colours in [0, 1], found {rgb.min():.3g}..{rgb.max():.3g}"
        )
    columns = {c: offsets[c].to_numpy() for c in gt.float_columns(0)}
    world = mesh.positions.astype(np.float64) + offsets[gt.POSITION].to_numpy(dtype=np.float64)
    columns.update({c: world[:, i] for i, c in enumerate(gt.POSITION)})
    columns.update({c: gt.dc_from_rgb(rgb[:, i]) for i, c in enumerate(gt.F_DC)})
    gaussians = gt.make_table(columns, avatar_id=Path(source).stem, sh_degree=0, frame="global")
    binding = lam_binding(mesh, world, skin_name)
    hidden = export_marks(mesh, skin_name).hidden
    if hidden.size:  # Gaussians an edit removed: kept in the archive (counts must match) but not part of the avatar
        keep = np.ones(len(gaussians), dtype=bool)
        keep[hidden] = False
        gaussians = gt.with_attrs(gaussians[keep].reset_index(drop=True), gaussians)
        binding = binding[keep]
    return LamAvatar(files.source, files.sha256, mesh, gaussians, binding)


def _stamp(source: Path) -> tuple:
    """What must change for a cached parse to be stale: size and mtime of the archive (or of a folder's files)."""
    paths = [source] if source.is_file() else sorted(p for p in [*source.glob("*"), *source.glob("*/*")] if p.is_file())
    return tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in paths)


@lru_cache(maxsize=4)
def _parse_cached(source: str, stamp: tuple) -> LamAvatar:
    del stamp  # part of the cache key only
    return _parse(source)


def load_lam(source: str | Path) -> LamAvatar:
    """Parse a LAM ``.zip`` or folder once per path and modification time (both datasets of one run share it)."""
    path = Path(source)
    if not path.exists():
        raise AvatarInputError(
            str(path), None, "expected a LAM avatar: a .zip archive or a folder holding skin.glb and offset.ply"
        )
    return _parse_cached(str(path), _stamp(path))


def _corner_costs(mesh: HeadMesh, points: np.ndarray, corner_vertex: np.ndarray, corner_face: np.ndarray) -> np.ndarray:
    """How far each (vertex, incident face) binding would carry its Gaussian from ``point + morph delta``, summed over targets.

    Bound to a face, a Gaussian follows that face's rotation and scale; LAM's own Gaussians only translate with
    their vertex. Per morph target at full weight this measures the squared gap between the two.
    """
    faces = mesh.faces
    rest = face_frames(mesh.positions, faces)
    rel = points[corner_vertex] - rest.centers[corner_face]  # (C, 3)
    local = np.einsum("cji,cj->ci", rest.rotations[corner_face], rel) / rest.scales[corner_face, None]
    cost = np.zeros(len(corner_vertex))
    for delta in mesh.deltas:
        moved = np.flatnonzero(np.abs(delta).max(axis=1) > 0)
        if not moved.size:
            continue
        touched = np.flatnonzero(np.isin(faces, moved).any(axis=1))
        frames = face_frames(mesh.positions + delta, faces[touched])
        lookup = np.full(len(faces), -1)
        lookup[touched] = np.arange(len(touched))
        rows = lookup[corner_face]
        hit = rows >= 0
        r = rows[hit]
        placed = frames.scales[r, None] * np.einsum("cij,cj->ci", frames.rotations[r], local[hit]) + frames.centers[r]
        target = points[corner_vertex[hit]] + delta[corner_vertex[hit]]
        cost[hit] += ((placed - target) ** 2).sum(axis=1)
    return cost


def bind_to_faces(mesh: HeadMesh, points: np.ndarray, source: str | None = None) -> np.ndarray:
    """One triangle per Gaussian among those around its vertex: the one whose frame best follows the morph targets.

    Ties (e.g. a mesh without morph targets) go to the larger triangle, then the lower face index; degenerate
    triangles are never chosen while the vertex has another one.
    """
    faces, positions = mesh.faces, np.asarray(mesh.positions, dtype=np.float64)
    v = positions[faces]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    corner_vertex = faces.reshape(-1)
    corner_face = np.repeat(np.arange(len(faces)), 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        cost = _corner_costs(mesh, np.asarray(points, dtype=np.float64), corner_vertex, corner_face)
    degenerate = ~(area[corner_face] > 1e-14) | ~np.isfinite(cost)
    cost = np.where(degenerate, np.inf, np.round(cost, 12))  # rounding: equal costs tie-break on area, not on noise
    order = np.lexsort((corner_face, -area[corner_face], cost, corner_vertex))
    first = np.ones(len(order), dtype=bool)
    first[1:] = corner_vertex[order][1:] != corner_vertex[order][:-1]
    binding = np.full(len(positions), -1, dtype=np.int64)
    binding[corner_vertex[order][first]] = corner_face[order][first]
    lonely = np.flatnonzero(binding < 0)
    if lonely.size:
        raise AvatarInputError(
            source, "faces", f"expected every vertex on a triangle, found {lonely.size} on none (first {lonely[0]})"
        )
    return binding


@dataclass(frozen=True)
class ExportMarks:
    """What the project's LAM writer records in ``skin.glb`` (mesh ``extras``) so that its archives read back exactly.

    LAM draws Gaussian ``i`` on vertex ``i``; a Gaussian added by an edit gets its own vertex, placed on its
    triangle but on no triangle of the index buffer, so its triangle is recorded here. Gaussians an edit
    removed keep their vertex (the counts must match) with zero opacity, and are listed as hidden.
    """

    first_appended: int  # vertices from here on were added by the writer
    faces: np.ndarray  # (V - first_appended,) the triangle each added vertex (and its Gaussian) is bound to
    hidden: np.ndarray  # vertex indices whose Gaussian is not part of the avatar

    def to_extras(self) -> dict:
        return {
            "version": 1,
            "first_appended_vertex": int(self.first_appended),
            "appended_vertex_faces": [int(f) for f in self.faces],
            "hidden_vertices": [int(v) for v in self.hidden],
        }


EXPORT_EXTRAS = "faceparts_export"


def export_marks(mesh: HeadMesh, source: str | None = None) -> ExportMarks:
    """The writer's marks of a head mesh (none for LAM's own archives), validated against the mesh."""
    count = mesh.num_vertices
    raw = mesh.extras.get(EXPORT_EXTRAS)
    if raw is None:
        return ExportMarks(count, np.zeros(0, np.int64), np.zeros(0, np.int64))
    field = f"extras.{EXPORT_EXTRAS}"
    try:
        first = int(raw["first_appended_vertex"])
        # glTF writers (pygltflib among them) drop empty lists: absent means none
        faces = np.asarray(raw.get("appended_vertex_faces", []), dtype=np.int64).reshape(-1)
        hidden = np.asarray(raw.get("hidden_vertices", []), dtype=np.int64).reshape(-1)
    except (AttributeError, KeyError, TypeError, ValueError) as exc:
        raise AvatarInputError(
            source, field, f"expected first_appended_vertex, appended_vertex_faces and hidden_vertices ({exc!r})"
        ) from exc
    if not 0 < first <= count or len(faces) != count - first:
        raise AvatarInputError(
            source, field, f"expected {count - first} appended vertex faces for vertices {first}..{count - 1}, found {len(faces)}"
        )
    if faces.size and (faces.min() < 0 or faces.max() >= len(mesh.faces)):
        raise AvatarInputError(source, field, f"expected appended vertex faces in 0..{len(mesh.faces) - 1}")
    if hidden.size and (hidden.min() < 0 or hidden.max() >= count):
        raise AvatarInputError(source, field, f"expected hidden vertices in 0..{count - 1}")
    if mesh.faces.size and mesh.faces.max() >= first:
        raise AvatarInputError(source, field, f"expected triangles only on vertices 0..{first - 1}")
    return ExportMarks(first, faces, np.unique(hidden))


def lam_binding(mesh: HeadMesh, points: np.ndarray, source: str | None = None) -> np.ndarray:
    """The triangle of every vertex's Gaussian: :func:`bind_to_faces` for the mesh's own, the writer's marks for added ones."""
    marks = export_marks(mesh, source)
    first = marks.first_appended
    own = (
        mesh
        if first == mesh.num_vertices
        else HeadMesh(mesh.positions[:first], mesh.faces, mesh.target_names, mesh.deltas[:, :first])
    )
    return np.concatenate([bind_to_faces(own, np.asarray(points)[:first], source), marks.faces])


def lam_rig(mesh: HeadMesh, weights: np.ndarray, turn: bool = True) -> Rig:
    """Rig of the head mesh posed by morph-target ``weights (T, M)``, then turned gently about the neck."""
    vertices = mesh.positions[None].astype(np.float64) + np.einsum("tm,mvc->tvc", weights.astype(np.float64), mesh.deltas)
    if turn:
        pivot = turn_pivot(mesh.positions)
        vertices = np.einsum("tij,tvj->tvi", head_turn(len(weights)), vertices - pivot) + pivot
    return Rig(faces=mesh.faces.astype(np.int64), vertices=vertices.astype(np.float32), regions={}, neutral_timestep=0)


def read_lam(
    source: str | Path,
    clip: str | Path | ArkitClip | None = None,
    timesteps: int = DEFAULT_TIMESTEPS,
    avatar_id: str | None = None,
) -> tuple[pd.DataFrame, Rig]:
    """A LAM avatar (``.zip`` or folder) -> (triangle-local Gaussian table, rig of ``timesteps`` driven by ``clip``)."""
    lam = load_lam(source)
    mesh = lam.mesh
    if clip is None:
        weights = own_clip_weights(mesh.target_names, timesteps)
        clip_name = "the project's own clip"
    else:
        clip = clip if isinstance(clip, ArkitClip) else read_clip(clip)
        weights = clip_weights(clip, mesh.target_names, timesteps)
        clip_name = clip.source
    rig = validate_rig(lam_rig(mesh, weights), lam.source)
    world = lam.gaussians.copy()
    world[gt.BINDING] = lam.binding.astype(np.int32)
    world.attrs = {**lam.gaussians.attrs, gt.ATTR_SOURCE: lam.source}
    local = localize(world, rig, rig.neutral_timestep)
    table = gt.make_table(
        {c: local[c].to_numpy() for c in gt.table_columns(0, True)},
        avatar_id=avatar_id or Path(lam.source).stem,
        sh_degree=0,
        source_sha256=lam.sha256,
        source_file=lam.source,
        frame="local",
    )
    log.info(
        "%s: LAM avatar, %d Gaussians bound to %d triangles, rig of %d timesteps from %s",
        lam.source,
        len(table),
        mesh.faces.shape[0],
        rig.num_timesteps,
        clip_name,
    )
    return table, rig


def read_lam_folder(
    folder: str | Path, clip: str | Path | None = None, timesteps: int = DEFAULT_TIMESTEPS, avatar_id: str | None = None
) -> tuple[pd.DataFrame, Rig] | None:
    """The LAM avatar of an avatar folder, or None: its clip is ``arkit_clip.json`` beside it, else ``clip``."""
    source = find_lam(folder)
    if source is None:
        return None
    beside = Path(folder) / CLIP_FILE
    return read_lam(source, beside if beside.is_file() else clip, timesteps, avatar_id or Path(folder).name)
