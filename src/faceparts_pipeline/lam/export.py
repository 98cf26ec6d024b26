"""``write_lam``: an avatar on a LAM archive's topology -> a LAM archive (zip bytes) that LAM's renderer animates.

LAM draws Gaussian ``i`` at ``POSITION[i] + offset[i]`` of ``skin.glb`` vertex ``i`` and moves it with
that vertex (morph targets, bone ``head``), so ``offset.ply`` must hold exactly one row per vertex.
Each Gaussian of the avatar that is still one of the source archive's (same place at the neutral
timestep, same triangle) keeps its vertex; every other Gaussian (a transferred part) becomes a new
vertex on its triangle: position, morph deltas and any other per-vertex data are the barycentric
combination of the triangle's corners at the point nearest the Gaussian, skin weights are blended.
Source Gaussians the avatar no longer has keep their vertex with zero opacity. What the project's
reader needs to read the archive back exactly (the triangles of the new vertices, the hidden ones)
goes into the head mesh's ``extras`` (:class:`~faceparts_pipeline.lam.avatar.ExportMarks`).

A pure function over bytes: no file is touched here (datasets and the CLI write atomically).
"""

from __future__ import annotations

import io
import json
import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pygltflib
from plyfile import PlyData, PlyElement
from scipy.spatial import cKDTree

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.gaussian_ply import read_ply
from faceparts_pipeline.formats.gltf_mesh import COMPONENT_DTYPES, COMPONENTS, HeadMesh, _pick_primitive, _Reader, read_head_mesh
from faceparts_pipeline.formats.lam_archive import OFFSET, SKIN, read_lam_zip, write_lam_zip
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam.avatar import EXPORT_EXTRAS, ExportMarks, bind_to_faces, export_marks, lam_binding
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)
ANIMATION, VERTEX_ORDER = "animation.glb", "vertex_order.json"
# LAM's renderer keeps the rest mesh and every morph target in one 4096 x 2048 texture, one texel per vertex each
MORPH_TEXELS = 4096 * 2048
UINT16_MAX = 65535
SAME_PLACE_M = 1e-6  # a Gaussian within this of a source Gaussian (and on its triangle) is that Gaussian
HIDDEN_LOGIT = -100.0  # sigmoid(-100) ~ 4e-44: nothing drawn


@dataclass(frozen=True)
class _Plan:
    """Which Gaussian goes on which vertex of the exported mesh."""

    vertex_of_row: np.ndarray  # (N,) the vertex each avatar row is drawn on
    new_faces: np.ndarray  # (K,) the triangle of each new vertex
    new_weights: np.ndarray  # (K, 3) barycentric weights of each new vertex on its triangle
    hidden: np.ndarray  # source vertices no row is drawn on


def check_limits(vertices: int, morph_targets: int, source: str) -> None:
    """Refuse a mesh LAM's renderer cannot hold: (vertices x (morph targets + 1)) texels of a 4096 x 2048 texture."""
    texels = vertices * (morph_targets + 1)
    if texels > MORPH_TEXELS:
        most = MORPH_TEXELS // (morph_targets + 1)
        raise AvatarInputError(
            source,
            "vertices",
            f"expected at most {most} vertices for LAM's renderer ({morph_targets} morph targets + the rest mesh share "
            f"one 4096 x 2048 texture: vertices x {morph_targets + 1} <= {MORPH_TEXELS}); the export needs {vertices}",
        )


def _nearest_on_triangle(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Barycentric weights ``(N, 3)`` of the point of each triangle ``corners (N, 3, 3)`` nearest each point."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    e0, e1, p = b - a, c - a, points - a
    d00, d01, d11 = (e0 * e0).sum(1), (e0 * e1).sum(1), (e1 * e1).sum(1)
    d20, d21 = (p * e0).sum(1), (p * e1).sum(1)
    denom = d00 * d11 - d01 * d01
    with np.errstate(invalid="ignore", divide="ignore"):
        v = (d11 * d20 - d01 * d21) / denom
        w = (d00 * d21 - d01 * d20) / denom
    weights = np.stack([1 - v - w, v, w], axis=1)
    weights = np.where(np.isfinite(weights), weights, 1 / 3)
    outside = (weights < 0).any(axis=1)
    if outside.any():  # outside the triangle: the nearest point of the three edges
        best = np.full(outside.sum(), np.inf)
        chosen = np.zeros((outside.sum(), 3))
        for i, j in ((0, 1), (1, 2), (2, 0)):
            start, end = corners[outside, i], corners[outside, j]
            edge = end - start
            with np.errstate(invalid="ignore", divide="ignore"):
                t = np.clip(((points[outside] - start) * edge).sum(1) / (edge * edge).sum(1), 0, 1)
            t = np.where(np.isfinite(t), t, 0.0)
            dist = np.linalg.norm(start + t[:, None] * edge - points[outside], axis=1)
            better = dist < best
            best[better] = dist[better]
            edge_weights = np.zeros((better.sum(), 3))
            edge_weights[:, i], edge_weights[:, j] = 1 - t[better], t[better]
            chosen[better] = edge_weights
        weights[outside] = chosen
    return weights


def _plan(world: np.ndarray, binding: np.ndarray, mesh: HeadMesh, source_world: np.ndarray, source_binding: np.ndarray,
          source_hidden: np.ndarray, positions: np.ndarray, name: str, exclude: np.ndarray | None = None) -> _Plan:  # fmt: skip
    """Match the avatar's rows to the source's Gaussians; the rest (and ``exclude``) become new vertices on their triangles."""
    count = len(source_world)
    visible = np.ones(count, dtype=bool)
    visible[source_hidden] = False
    distance, nearest = cKDTree(source_world).query(world, distance_upper_bound=SAME_PLACE_M)
    candidate = np.isfinite(distance)
    nearest = np.where(candidate, nearest, 0)
    candidate &= visible[nearest] & (binding == source_binding[nearest])
    if exclude is not None:
        candidate[exclude] = False
    vertex_of_row = np.full(len(world), -1, dtype=np.int64)
    taken = np.zeros(count, dtype=bool)
    for row in np.flatnonzero(candidate):  # one row per source Gaussian: the first (a target's own rows come first)
        if not taken[nearest[row]]:
            taken[nearest[row]] = True
            vertex_of_row[row] = nearest[row]
    new_rows = np.flatnonzero(vertex_of_row < 0)
    vertex_of_row[new_rows] = count + np.arange(len(new_rows))
    new_faces = binding[new_rows].astype(np.int64)
    weights = _nearest_on_triangle(world[new_rows], positions[mesh.faces[new_faces]])
    log.info(
        "%s: %d of the source's %d Gaussians kept, %d new vertices, %d source Gaussians hidden",
        name,
        int(taken.sum()),
        int(visible.sum()),
        len(new_rows),
        int((~taken).sum()),
    )
    return _Plan(vertex_of_row, new_faces, weights, np.flatnonzero(~taken))


# --- skin.glb -----------------------------------------------------------------------------------


def _accessor_users(gltf: pygltflib.GLTF2, head: pygltflib.Primitive) -> set[int]:
    """Accessors that something other than the head's vertex attributes uses (indices, other meshes, skins, animations)."""
    used = set()
    for mesh in gltf.meshes:
        for primitive in mesh.primitives:
            if primitive.indices is not None:
                used.add(primitive.indices)
            if primitive is not head:
                used.update(v for v in primitive.attributes.__dict__.values() if isinstance(v, int))
                used.update(v for t in primitive.targets or [] for v in t.values() if isinstance(v, int))
    used.update(s.inverseBindMatrices for s in gltf.skins if s.inverseBindMatrices is not None)
    for animation in gltf.animations:
        for sampler in animation.samplers:
            used.update((sampler.input, sampler.output))
    return used


def _blend_joints(
    joints: np.ndarray, weights: np.ndarray, corners: np.ndarray, bary: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Skin weights of new vertices: the corners' (joint, weight) pairs scaled by the barycentric weights, the 4 largest kept."""
    k = len(corners)
    if not k:
        return np.zeros((0, joints.shape[1]), dtype=np.int64), np.zeros((0, weights.shape[1]))
    pairs_joint = joints[corners].reshape(k, -1)  # (K, 3 * 4)
    pairs_weight = (weights[corners] * bary[:, :, None]).reshape(k, -1)
    out_joints = np.zeros((k, 4), dtype=np.int64)
    out_weights = np.zeros((k, 4))
    for row in range(k):
        summed: dict[int, float] = {}
        for joint, weight in zip(pairs_joint[row], pairs_weight[row], strict=True):
            if weight > 0:
                summed[int(joint)] = summed.get(int(joint), 0.0) + float(weight)
        top = sorted(summed.items(), key=lambda item: (-item[1], item[0]))[:4]
        for slot, (joint, weight) in enumerate(top):
            out_joints[row, slot], out_weights[row, slot] = joint, weight
    total = out_weights.sum(axis=1, keepdims=True)
    out_weights = np.divide(out_weights, total, out=np.zeros_like(out_weights), where=total > 0)
    return out_joints, out_weights


def _encode(values: np.ndarray, accessor: pygltflib.Accessor) -> bytes:
    """Values (float64) in the accessor's component type, little endian (normalised integers re-quantised)."""
    dtype = np.dtype(COMPONENT_DTYPES[accessor.componentType]).newbyteorder("<")
    if dtype.kind == "f":
        return values.astype(dtype).tobytes()
    info = np.iinfo(dtype)
    scaled = values * info.max if accessor.normalized else values
    return np.clip(np.rint(scaled), info.min, info.max).astype(dtype).tobytes()


class _Blob:
    """A new binary buffer, built view by view (4-byte aligned)."""

    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[pygltflib.BufferView] = []

    def add(self, data: bytes, like: pygltflib.BufferView | None = None, target: int | None = None) -> int:
        while len(self.data) % 4:
            self.data.append(0)
        view = pygltflib.BufferView(buffer=0, byteOffset=len(self.data), byteLength=len(data))
        if like is not None:
            view.byteStride, view.target, view.name = like.byteStride, like.target, like.name
        else:
            view.target = target
        self.views.append(view)
        self.data.extend(data)
        return len(self.views) - 1


def _write_skin(skin: bytes, source: str, plan: _Plan, positions: np.ndarray, marks: ExportMarks) -> bytes:
    """``skin.glb`` with the new vertices appended to every per-vertex accessor of the head and the marks in its extras."""
    gltf = pygltflib.GLTF2.load_from_bytes(skin)
    reader = _Reader(gltf, source)
    mesh_index, primitive = _pick_primitive(gltf, source)
    count = gltf.accessors[primitive.attributes.POSITION].count
    corners = gltf_faces(reader, primitive, count)[plan.new_faces]  # (K, 3)
    bary = plan.new_weights
    total = count + len(corners)
    attributes = {k: v for k, v in primitive.attributes.__dict__.items() if v is not None}
    targets = [idx for target in primitive.targets or [] for idx in target.values() if idx is not None]
    others = _accessor_users(gltf, primitive)
    per_vertex = set(attributes.values()) | set(targets)
    per_vertex |= {i for i, a in enumerate(gltf.accessors) if a.count == count and i not in others}
    joints_index, weights_index = attributes.get("JOINTS_0"), attributes.get("WEIGHTS_0")
    new_values: dict[int, np.ndarray] = {}
    for index in sorted(per_vertex):
        values = reader.accessor(index, f"accessor {index}")
        if index == attributes.get("POSITION"):
            values = positions[:count].astype(np.float64)  # the rig's neutral mesh (the source's unless reshaped)
        new_values[index] = np.concatenate([values, np.einsum("kc,kcw->kw", bary, values[corners])])
    if joints_index is not None and weights_index is not None:
        joints, weights = new_values[joints_index][:count], new_values[weights_index][:count]
        new_joints, new_weights = _blend_joints(joints.astype(np.int64), weights, corners, bary)
        new_values[joints_index] = np.concatenate([joints, new_joints])
        new_values[weights_index] = np.concatenate([weights, new_weights])
    if "NORMAL" in attributes:
        normals = new_values[attributes["NORMAL"]]
        length = np.linalg.norm(normals[count:], axis=1, keepdims=True)
        normals[count:] = np.divide(normals[count:], length, out=normals[count:], where=length > 0)
    index_type = pygltflib.UNSIGNED_INT if total - 1 > UINT16_MAX else None

    blob, old = _Blob(), gltf.binary_blob() or b""
    kept_views: dict[int, int] = {}

    def keep_view(view_index: int | None) -> int | None:
        if view_index is None:
            return None
        if view_index not in kept_views:
            view = gltf.bufferViews[view_index]
            start = view.byteOffset or 0
            kept_views[view_index] = blob.add(old[start : start + view.byteLength], like=view)
        return kept_views[view_index]

    for index, accessor in enumerate(gltf.accessors):
        if index not in new_values:
            accessor.bufferView = keep_view(accessor.bufferView)
            if accessor.sparse is not None:
                accessor.sparse.indices.bufferView = keep_view(accessor.sparse.indices.bufferView)
                accessor.sparse.values.bufferView = keep_view(accessor.sparse.values.bufferView)
            continue
        values = new_values[index]
        width = COMPONENTS[accessor.type]
        values = values.reshape(total, width)
        sparse = accessor.sparse if accessor.bufferView is None and accessor.sparse is not None else None
        if sparse is not None:  # stay sparse: the old rows that differ from zero, then the new ones
            changed = np.flatnonzero(np.abs(values).max(axis=1) > 0)
            kind = index_type or sparse.indices.componentType
            if kind == pygltflib.UNSIGNED_BYTE and total - 1 > 255:
                kind = pygltflib.UNSIGNED_SHORT
            idx_dtype = np.dtype(COMPONENT_DTYPES[kind]).newbyteorder("<")
            sparse.count = len(changed)
            sparse.indices.componentType = kind
            sparse.indices.bufferView = blob.add(changed.astype(idx_dtype).tobytes())
            sparse.indices.byteOffset = 0
            sparse.values.bufferView = blob.add(_encode(values[changed], accessor))
            sparse.values.byteOffset = 0
            accessor.bufferView = None
            if not changed.size:
                accessor.sparse = None
        else:  # dense (a sparse block over a dense base is written dense)
            like = gltf.bufferViews[accessor.bufferView] if accessor.bufferView is not None else None
            data = _encode(values, accessor)
            accessor.bufferView = blob.add(data, target=like.target if like is not None else pygltflib.ARRAY_BUFFER)
            accessor.sparse = None
        accessor.byteOffset = None if accessor.bufferView is None else 0  # glTF: no byteOffset without a bufferView
        accessor.count = total
        if accessor.min or accessor.max or index == attributes.get("POSITION") or index in targets:
            accessor.min = values.min(axis=0).astype(np.float32).tolist()
            accessor.max = values.max(axis=0).astype(np.float32).tolist()
    for image in gltf.images:
        image.bufferView = keep_view(image.bufferView)
    gltf.bufferViews = blob.views
    gltf.buffers = [pygltflib.Buffer(byteLength=len(blob.data))]
    gltf.set_binary_blob(bytes(blob.data))
    extras = gltf.meshes[mesh_index].extras
    gltf.meshes[mesh_index].extras = {**(extras if isinstance(extras, dict) else {}), EXPORT_EXTRAS: marks.to_extras()}
    return b"".join(gltf.save_to_bytes())


def gltf_faces(reader: _Reader, primitive: pygltflib.Primitive, count: int) -> np.ndarray:
    """The primitive's triangles ``(F, 3)`` (no index buffer: consecutive vertices)."""
    if primitive.indices is None:
        return np.arange(count, dtype=np.int64).reshape(-1, 3)
    return reader.accessor(primitive.indices, "indices")[:, 0].astype(np.int64).reshape(-1, 3)


# --- offset.ply ---------------------------------------------------------------------------------


def _write_offsets(offset: bytes, source: str, rows: dict[str, np.ndarray], total: int, hidden: np.ndarray) -> bytes:
    """``offset.ply`` in the source's own layout: its rows where kept, then one row per new vertex, hidden ones transparent."""
    ply = read_ply(offset, source)
    element = ply["vertex"]
    old = np.asarray(element.data)
    out = np.zeros(total, dtype=old.dtype.newbyteorder("<"))
    out[: len(old)] = old
    vertices = rows.pop("vertex")
    for name, values in rows.items():
        if name not in out.dtype.names:
            raise AvatarInputError(source, name, f"expected LAM's offset.ply properties, {name} is missing")
        out[name][vertices] = values
    out["opacity"][hidden] = HIDDEN_LOGIT
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(out, "vertex")], text=False, byte_order="<").write(buffer)
    return buffer.getvalue()


# --- the archive --------------------------------------------------------------------------------


def write_lam(table: pd.DataFrame, rig: Rig, archive: bytes, source: str = "<source archive>", name: str | None = None) -> bytes:
    """The avatar ``table`` (triangle-local, bound) with its ``rig``, on the topology of the LAM ``archive``: a LAM zip.

    ``name`` is the folder inside the zip (default: the source's). Every check runs before anything is
    built, so a refused export costs nothing and writes nothing.
    """
    lam = read_lam_zip(archive, source)
    name = name or lam.folder or "avatar"
    if "/" in name or name in ("", ".", ".."):
        raise AvatarInputError(source, "name", f"expected a folder name without '/', found {name!r}")
    if gt.BINDING not in table.columns or table.attrs.get(gt.ATTR_FRAME, "local") != "local":
        raise AvatarInputError(
            table.attrs.get(gt.ATTR_SOURCE) or "avatar", "binding_0", "expected a rigged (triangle-local) avatar to write as LAM"
        )
    gt.validate_table(table)
    skin_name, offset_name = f"{source}/{SKIN}", f"{source}/{OFFSET}"
    mesh = read_head_mesh(lam.members[SKIN], skin_name)
    if rig.faces.shape != mesh.faces.shape or not np.array_equal(rig.faces, mesh.faces) or rig.num_vertices != mesh.num_vertices:
        raise AvatarInputError(
            source,
            "faces",
            f"expected the avatar on this LAM archive's topology ({mesh.num_vertices} vertices / {len(mesh.faces)} triangles), "
            f"found a rig of {rig.num_vertices} vertices / {rig.num_faces} triangles",
        )
    if len(table) and int(table[gt.BINDING].max()) >= len(mesh.faces):
        raise AvatarInputError(source, "binding_0", f"expected triangles 0..{len(mesh.faces) - 1}")
    offsets = read_ply(lam.members[OFFSET], offset_name)["vertex"].data
    if len(offsets) != mesh.num_vertices:
        raise AvatarInputError(source, OFFSET, f"expected {mesh.num_vertices} rows (one per {SKIN} vertex), found {len(offsets)}")
    if ANIMATION not in lam.members:
        raise AvatarInputError(source, ANIMATION, f"expected {ANIMATION} in the source archive: LAM's renderer needs it")
    order = _vertex_order(lam.members.get(VERTEX_ORDER), source, mesh.num_vertices)
    source_world = mesh.positions.astype(np.float64) + np.stack([offsets[c] for c in gt.POSITION], axis=1).astype(np.float64)
    source_binding = lam_binding(mesh, source_world, skin_name)
    marks = export_marks(mesh, skin_name)
    positions = rig.vertices_at(rig.neutral_timestep).astype(np.float64)
    world = globalize(table, rig, rig.neutral_timestep)
    xyz = world[gt.POSITION].to_numpy(np.float64)
    binding = table[gt.BINDING].to_numpy().astype(np.int64)
    plan = _plan(xyz, binding, mesh, source_world, source_binding, marks.hidden, positions, name)
    check_limits(mesh.num_vertices + len(plan.new_faces), len(mesh.target_names), source)
    moved = ~np.isclose(positions, mesh.positions, rtol=0, atol=1e-7).all(axis=1)
    new_positions, offset_xyz = _place(plan, positions, mesh, xyz, offsets, moved)
    if moved.any():  # a reshaped neutral mesh (hair transplant): the reader must still choose each kept row's triangle
        log.info("%s: %d vertices of the rig's neutral mesh differ from the source's; the rig's are written", name, moved.sum())
        differ = _rebound_rows(mesh, np.concatenate([positions, new_positions]), offset_xyz, plan, binding, marks, name)
        if differ.size:
            plan = _plan(xyz, binding, mesh, source_world, source_binding, marks.hidden, positions, name, exclude=differ)
            new_positions, offset_xyz = _place(plan, positions, mesh, xyz, offsets, moved)
    total = mesh.num_vertices + len(plan.new_faces)
    check_limits(total, len(mesh.target_names), source)
    all_positions = np.concatenate([positions, new_positions])
    out_marks = ExportMarks(
        marks.first_appended, np.concatenate([marks.faces, plan.new_faces]).astype(np.int64), plan.hidden.astype(np.int64)
    )
    degree = gt.sh_degree_of(table)
    if degree:
        log.warning("%s: LAM stores SH degree 0 only; the avatar's degree-%d view-dependent colour is dropped", name, degree)
    rgb = np.clip(gt.rgb_from_dc(world[gt.F_DC].to_numpy(np.float64)), 0.0, 1.0)
    rows = {"vertex": plan.vertex_of_row}
    rows.update({c: offset_xyz[:, i] for i, c in enumerate(gt.POSITION)})
    rows.update({c: rgb[:, i] for i, c in enumerate(gt.F_DC)})
    rows.update({c: world[c].to_numpy(np.float32) for c in [gt.OPACITY, *gt.SCALE, *gt.ROTATION]})
    offset_ply = _write_offsets(lam.members[OFFSET], offset_name, rows, total, plan.hidden)
    skin = _write_skin(lam.members[SKIN], skin_name, plan, all_positions, out_marks)
    order = json.dumps([*order, *range(mesh.num_vertices, total)]).encode()  # the new vertices after the source's
    members = {**lam.members, SKIN: skin, OFFSET: offset_ply, VERTEX_ORDER: order}
    return write_lam_zip(name, members)


def _place(plan: _Plan, positions: np.ndarray, mesh: HeadMesh, xyz: np.ndarray, offsets: np.ndarray,
           moved: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The new vertices ``(K, 3)`` and every row's offset from its vertex (a kept row on an unmoved vertex: the source's own)."""
    new_positions = np.einsum("kc,kcd->kd", plan.new_weights, positions[mesh.faces[plan.new_faces]])
    all_positions = np.concatenate([positions, new_positions]).astype(np.float32).astype(np.float64)  # as stored
    offset_xyz = xyz - all_positions[plan.vertex_of_row]
    same = plan.vertex_of_row < mesh.num_vertices
    same[same] = ~moved[plan.vertex_of_row[same]]
    source_offsets = np.stack([offsets[c] for c in gt.POSITION], axis=1)
    offset_xyz[same] = source_offsets[plan.vertex_of_row[same]]  # the source's own bits: its binding reads back the same
    return new_positions, offset_xyz


def _rebound_rows(mesh: HeadMesh, positions: np.ndarray, offsets: np.ndarray, plan: _Plan, binding: np.ndarray,
                  marks: ExportMarks, name: str) -> np.ndarray:  # fmt: skip
    """Kept rows whose triangle the reader would choose differently on the written mesh (they need a vertex of their own)."""
    first = marks.first_appended
    rows = np.flatnonzero(plan.vertex_of_row < first)
    points = positions[:first].copy()
    points[plan.vertex_of_row[rows]] = positions[plan.vertex_of_row[rows]] + offsets[rows]
    head = HeadMesh(positions[:first].astype(np.float32), mesh.faces, mesh.target_names, mesh.deltas[:, :first])
    chosen = bind_to_faces(head, points, name)
    return rows[chosen[plan.vertex_of_row[rows]] != binding[rows]]


def _vertex_order(data: bytes | None, source: str, count: int) -> list:
    """The source's ``vertex_order.json`` (identity where it has none), checked: one entry per vertex."""
    order = list(range(count))
    if data is not None:
        try:
            order = json.loads(data)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise AvatarInputError(source, VERTEX_ORDER, f"expected a JSON list of vertex indices ({exc})") from exc
        if not isinstance(order, list) or len(order) != count:
            raise AvatarInputError(source, VERTEX_ORDER, f"expected a list of {count} vertex indices")
    return order
