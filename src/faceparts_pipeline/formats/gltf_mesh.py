"""The glTF head mesh (a LAM ``skin.glb``): positions, triangles and ARKit-named morph targets, read from bytes.

pygltflib parses the document and gives the binary blob; this module turns accessors into NumPy
arrays (by ``componentType`` / ``type``, honouring ``byteStride``, ``normalized`` and **sparse**
accessors, which LAM uses for most morph targets: no ``bufferView``, only changed vertices stored). Read only here:
the project writes a ``skin.glb`` only as an edit of a LAM archive's own (:func:`faceparts_pipeline.lam.export.write_lam`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pygltflib
from scipy.spatial.transform import Rotation

from faceparts_pipeline.errors import AvatarInputError

log = logging.getLogger(__name__)
TRIANGLES = 4
COMPONENT_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


@dataclass(frozen=True)
class HeadMesh:
    """A triangle mesh with morph targets: ``positions + sum_m w_m * deltas[m]`` is the posed mesh."""

    positions: np.ndarray  # (V, 3) float32
    faces: np.ndarray  # (F, 3) int64
    target_names: list[str]  # (M,)
    deltas: np.ndarray  # (M, V, 3) float32 position offsets of each morph target
    extras: dict = field(default_factory=dict)  # the head mesh's glTF ``extras`` (``targetNames``, the exporter's own)

    @property
    def num_vertices(self) -> int:
        return int(self.positions.shape[0])


class _Reader:
    """Accessor decoding over one glTF document and its binary blob."""

    def __init__(self, gltf: pygltflib.GLTF2, source: str) -> None:
        self.gltf, self.source = gltf, source
        blob = gltf.binary_blob()
        if blob is None and gltf.buffers:  # a .gltf with embedded (data URI) or external buffers
            try:
                gltf.convert_buffers(pygltflib.BufferFormat.BINARYBLOB)
            except Exception as exc:  # pygltflib raises several types for unreadable URIs
                raise AvatarInputError(source, "buffers", f"expected a binary glTF buffer ({type(exc).__name__}: {exc})") from exc
            blob = gltf.binary_blob()
        self.blob = blob or b""

    def _view(self, view_index: int | None, extra_offset: int, dtype: np.dtype, count: int, width: int, field: str) -> np.ndarray:
        """``count`` elements of ``width`` components from a bufferView, with its stride."""
        views = self.gltf.bufferViews
        if view_index is None or not 0 <= view_index < len(views):
            raise AvatarInputError(self.source, field, f"expected a valid bufferView index, found {view_index}")
        view = views[view_index]
        if (view.buffer or 0) != 0:
            raise AvatarInputError(self.source, field, f"expected data in the binary buffer 0, found buffer {view.buffer}")
        itemsize = np.dtype(dtype).itemsize * width
        stride = view.byteStride or itemsize
        start = (view.byteOffset or 0) + (extra_offset or 0)
        end = start + stride * (count - 1) + itemsize if count else start
        if end > (view.byteOffset or 0) + view.byteLength or end > len(self.blob):
            raise AvatarInputError(
                self.source, field, f"expected {count} x {width} values inside bufferView {view_index}, which is too short"
            )
        raw = np.frombuffer(self.blob, dtype=np.uint8, count=end - start, offset=start)
        if stride == itemsize:
            return raw.view(np.dtype(dtype).newbyteorder("<")).reshape(count, width)
        rows = np.lib.stride_tricks.as_strided(raw, shape=(count, itemsize), strides=(stride, 1))
        return np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder("<")).reshape(count, width)

    def accessor(self, index: int | None, field: str) -> np.ndarray:
        """An accessor as float64 ``(count, components)``, sparse substitutions applied."""
        accessors = self.gltf.accessors
        if index is None or not 0 <= index < len(accessors):
            raise AvatarInputError(self.source, field, f"expected a valid accessor index, found {index}")
        acc = accessors[index]
        field = f"{field} (accessor {index})"
        dtype = COMPONENT_DTYPES.get(acc.componentType)
        width = COMPONENTS.get(acc.type)
        if dtype is None or width is None:
            raise AvatarInputError(
                self.source, field, f"expected a known componentType/type, found {acc.componentType}/{acc.type}"
            )
        if acc.bufferView is not None:
            values = self._view(acc.bufferView, acc.byteOffset or 0, dtype, acc.count, width, field).astype(np.float64)
        else:  # all zeros unless sparse says otherwise (glTF 2.0, 3.6.2.3)
            values = np.zeros((acc.count, width), dtype=np.float64)
        if acc.normalized and dtype is not np.float32:
            values = _denormalise(values, dtype)
        if acc.sparse is not None and acc.sparse.count:
            sparse = acc.sparse
            idx_dtype = COMPONENT_DTYPES.get(sparse.indices.componentType)
            if idx_dtype not in (np.uint8, np.uint16, np.uint32):
                raise AvatarInputError(
                    self.source, f"{field} sparse.indices", f"expected unsigned indices, found {sparse.indices.componentType}"
                )
            ids = self._view(
                sparse.indices.bufferView, sparse.indices.byteOffset, idx_dtype, sparse.count, 1, f"{field} sparse.indices"
            )
            ids = ids[:, 0].astype(np.int64)
            if ids.size and (ids.min() < 0 or ids.max() >= acc.count):
                raise AvatarInputError(self.source, f"{field} sparse.indices", f"expected indices in 0..{acc.count - 1}")
            sub = self._view(
                sparse.values.bufferView, sparse.values.byteOffset, dtype, sparse.count, width, f"{field} sparse.values"
            )
            sub = sub.astype(np.float64)
            values[ids] = _denormalise(sub, dtype) if acc.normalized and dtype is not np.float32 else sub
        if not np.isfinite(values).all():
            raise AvatarInputError(self.source, field, "expected finite values, found NaN/inf")
        return values


def _denormalise(values: np.ndarray, dtype: type) -> np.ndarray:
    """Normalised integers to floats, as glTF defines them (signed: max(c / max, -1))."""
    info = np.iinfo(dtype)
    return np.maximum(values / info.max, -1.0) if info.min < 0 else values / info.max


def _node_matrix(node: pygltflib.Node) -> np.ndarray:
    if node.matrix:
        return np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T  # column-major in glTF
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_quat(node.rotation or [0, 0, 0, 1]).as_matrix() * np.asarray(node.scale or [1, 1, 1])
    matrix[:3, 3] = node.translation or [0, 0, 0]
    return matrix


def _world_matrix(gltf: pygltflib.GLTF2, node_index: int) -> np.ndarray:
    parents = {c: i for i, n in enumerate(gltf.nodes) for c in (n.children or [])}
    matrix, index, seen = _node_matrix(gltf.nodes[node_index]), node_index, {node_index}
    while index in parents and parents[index] not in seen:
        index = parents[index]
        seen.add(index)
        matrix = _node_matrix(gltf.nodes[index]) @ matrix
    return matrix


def _pick_primitive(gltf: pygltflib.GLTF2, source: str) -> tuple[int, pygltflib.Primitive]:
    """The head: among triangle primitives with positions, the one with morph targets and the most vertices."""
    candidates = []
    for mesh_index, mesh in enumerate(gltf.meshes):
        for primitive in mesh.primitives:
            if (
                primitive.attributes.POSITION is None
                or (primitive.mode if primitive.mode is not None else TRIANGLES) != TRIANGLES
            ):
                continue
            count = gltf.accessors[primitive.attributes.POSITION].count
            candidates.append((bool(primitive.targets), count, -mesh_index, mesh_index, primitive))
    if not candidates:
        raise AvatarInputError(source, "meshes", "expected a triangle mesh with POSITION (the LAM head)")
    if len(candidates) > 1:
        log.info("%s: %d triangle primitives, the head is the largest one with morph targets", source, len(candidates))
    best = max(candidates, key=lambda c: c[:3])
    return best[3], best[4]


def _target_names(gltf: pygltflib.GLTF2, mesh_index: int, primitive: pygltflib.Primitive, source: str) -> list[str]:
    count = len(primitive.targets or [])
    for extras in (gltf.meshes[mesh_index].extras, primitive.extras):
        names = (extras or {}).get("targetNames") if isinstance(extras, dict) else None
        if names is not None:
            if not isinstance(names, list) or len(names) != count or not all(isinstance(n, str) for n in names):
                raise AvatarInputError(source, "extras.targetNames", f"expected {count} morph target names, found {names!r:.200}")
            return list(names)
    if count:
        log.warning("%s: morph targets carry no names (extras.targetNames); calling them target_0..%d", source, count - 1)
    return [f"target_{i}" for i in range(count)]


def read_head_mesh(data: bytes, source: str) -> HeadMesh:
    """Parse a ``skin.glb``: the head mesh in world space (metres) and its morph target deltas."""
    try:
        gltf = pygltflib.GLTF2.load_from_bytes(data)
    except Exception as exc:  # pygltflib raises several types on malformed input
        raise AvatarInputError(
            source, "glb", f"expected a readable binary glTF (.glb) file ({type(exc).__name__}: {exc})"
        ) from exc
    if gltf is None:
        raise AvatarInputError(source, "glb", "expected a readable binary glTF (.glb) file")
    reader = _Reader(gltf, source)
    mesh_index, primitive = _pick_primitive(gltf, source)
    positions = reader.accessor(primitive.attributes.POSITION, "POSITION")
    if positions.shape[1] != 3:
        raise AvatarInputError(source, "POSITION", f"expected VEC3 positions, found {positions.shape[1]} components")
    count = len(positions)
    if primitive.indices is None:
        indices = np.arange(count, dtype=np.int64)
    else:
        indices = reader.accessor(primitive.indices, "indices")[:, 0].astype(np.int64)
    if indices.size % 3 or (indices.size and (indices.min() < 0 or indices.max() >= count)):
        raise AvatarInputError(
            source, "indices", f"expected a multiple of 3 vertex indices in 0..{count - 1}, found {indices.size}"
        )
    faces = indices.reshape(-1, 3)
    names = _target_names(gltf, mesh_index, primitive, source)
    deltas = np.zeros((len(names), count, 3), dtype=np.float64)
    for m, target in enumerate(primitive.targets or []):
        if "POSITION" in target and target["POSITION"] is not None:
            delta = reader.accessor(target["POSITION"], f"morph target {names[m]} POSITION")
            if delta.shape != (count, 3):
                raise AvatarInputError(source, f"morph target {names[m]}", f"expected {count} x 3 deltas, found {delta.shape}")
            deltas[m] = delta
    # a skinned mesh is drawn in its skeleton's space, not its node's (glTF 2.0, 3.7.3): positions are already world
    nodes = [i for i, n in enumerate(gltf.nodes) if n.mesh == mesh_index]
    if nodes and gltf.nodes[nodes[0]].skin is None:
        matrix = _world_matrix(gltf, nodes[0])
        if not np.allclose(matrix, np.eye(4)):
            positions = positions @ matrix[:3, :3].T + matrix[:3, 3]
            deltas = deltas @ matrix[:3, :3].T
    extras = gltf.meshes[mesh_index].extras
    extras = dict(extras) if isinstance(extras, dict) else {}
    return HeadMesh(positions.astype(np.float32), faces, names, deltas.astype(np.float32), extras)
