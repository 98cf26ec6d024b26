"""Fixtures for the LAM reader: the two real heads of ../shared/realdata, and tiny LAM archives built here.

The tiny archive is a real glTF (written with pygltflib: interleaved positions, uint16 indices, one dense
and two sparse morph targets, one of them sparse over a base bufferView) and a real offset.ply (plyfile).
"""

from __future__ import annotations

import io
import json
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygltflib
import pytest
from plyfile import PlyData, PlyElement

REALDATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "realdata"
HEADS = {"nyx": "lam_nyx.zip", "p2-1": "lam_p2-1.zip"}
CLIP = "arkit_clip.json"


def realdata_path(name: str) -> Path:
    """A file of ../shared/realdata, or skip the test saying why."""
    path = REALDATA / name
    if not path.exists():
        reason = f"real LAM data not available: {path} is absent (it ships beside the project, not in it)"
        print(reason)
        pytest.skip(reason)
    return path


@dataclass(frozen=True)
class TinyLam:
    """What a tiny LAM archive was built from, to compare the reader's output with."""

    positions: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3)
    targets: dict[str, np.ndarray]  # name -> dense (V, 3) deltas
    offsets: np.ndarray  # (V, 3)
    rgb: np.ndarray  # (V, 3)
    opacity: np.ndarray
    scales: np.ndarray  # (V, 3) log
    quats: np.ndarray  # (V, 4) unit, w first
    skin: bytes
    offset_ply: bytes


def _grid(n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """An n x n vertex sheet 8 cm wide at head height, facing +z, slightly curved."""
    u, v = np.meshgrid(np.linspace(-0.04, 0.04, n), np.linspace(1.56, 1.64, n))
    x, y = u.ravel(), v.ravel()
    z = 0.1 - 3.0 * x**2
    positions = np.stack([x, y, z], axis=1).astype(np.float32)
    faces = []
    for r in range(n - 1):
        for c in range(n - 1):
            a, b, d, e = r * n + c, r * n + c + 1, (r + 1) * n + c, (r + 1) * n + c + 1
            faces += [(a, b, e), (a, e, d)]
    return positions, np.asarray(faces, dtype=np.int64)


def build_glb(positions: np.ndarray, faces: np.ndarray, targets: dict[str, np.ndarray]) -> bytes:
    """A binary glTF of one mesh with morph targets, written with pygltflib.

    Positions are interleaved with dummy normals (byteStride 24). The first target is dense, the
    others sparse: the second without a bufferView (zeros base), the third over a dense base that it partly replaces.
    """
    n = len(positions)
    blob = bytearray()
    views: list[pygltflib.BufferView] = []
    accessors: list[pygltflib.Accessor] = []

    def add_view(data: bytes, stride: int | None = None) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), byteStride=stride))
        blob.extend(data)
        return len(views) - 1

    interleaved = np.concatenate([positions, np.full_like(positions, 7.0)], axis=1).astype("<f4")
    pos_view = add_view(interleaved.tobytes(), stride=24)
    accessors.append(
        pygltflib.Accessor(
            bufferView=pos_view,
            componentType=pygltflib.FLOAT,
            count=n,
            type=pygltflib.VEC3,
            min=positions.min(0).tolist(),
            max=positions.max(0).tolist(),
        )
    )
    idx_view = add_view(faces.astype("<u2").tobytes())
    accessors.append(
        pygltflib.Accessor(bufferView=idx_view, componentType=pygltflib.UNSIGNED_SHORT, count=faces.size, type="SCALAR")
    )
    target_refs = []
    for k, values in enumerate(targets.values()):
        delta = np.asarray(values, dtype="<f4")
        if k == 0:
            accessor = pygltflib.Accessor(
                bufferView=add_view(delta.tobytes()), componentType=pygltflib.FLOAT, count=n, type="VEC3"
            )
        else:
            base = np.zeros_like(delta)
            changed = np.flatnonzero(np.abs(delta).max(1) > 0)
            if k == 2:  # a dense base holding the first moved row, and a wrong value the sparse block replaces
                base[changed[0]] = delta[changed[0]]
                base[changed[1]] = 9.0
                changed = changed[1:]
            sparse = pygltflib.Sparse(
                count=len(changed),
                indices=pygltflib.AccessorSparseIndices(
                    bufferView=add_view(changed.astype("<u2").tobytes()), componentType=pygltflib.UNSIGNED_SHORT
                ),
                values=pygltflib.AccessorSparseValues(bufferView=add_view(delta[changed].tobytes())),
            )
            accessor = pygltflib.Accessor(
                bufferView=add_view(base.tobytes()) if k == 2 else None,
                componentType=pygltflib.FLOAT,
                count=n,
                type="VEC3",
                sparse=sparse,
            )
        accessors.append(accessor)
        target_refs.append({"POSITION": len(accessors) - 1})
    primitive = pygltflib.Primitive(
        attributes=pygltflib.Attributes(POSITION=0), indices=1, mode=pygltflib.TRIANGLES, targets=target_refs
    )
    gltf = pygltflib.GLTF2(
        scene=0,
        scenes=[pygltflib.Scene(nodes=[0])],
        nodes=[pygltflib.Node(mesh=0, name="head")],
        meshes=[pygltflib.Mesh(primitives=[primitive], weights=[0.0] * len(targets), extras={"targetNames": list(targets)})],
        accessors=accessors,
        bufferViews=views,
        buffers=[pygltflib.Buffer(byteLength=len(blob))],
    )
    gltf.set_binary_blob(bytes(blob))
    return b"".join(gltf.save_to_bytes())


def build_offset_ply(offsets: np.ndarray, rgb: np.ndarray, opacity: np.ndarray, scales: np.ndarray, quats: np.ndarray) -> bytes:
    """LAM's offset.ply layout: x y z nx ny nz f_dc_0..2 (RGB) opacity scale_0..2 rot_0..3, binary little endian."""
    names = ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2", "opacity", "scale_0", "scale_1", "scale_2"]
    names += ["rot_0", "rot_1", "rot_2", "rot_3"]
    values = np.concatenate([offsets, np.zeros_like(offsets), rgb, opacity[:, None], scales, quats], axis=1)
    out = np.empty(len(offsets), dtype=[(n, "<f4") for n in names])
    for i, name in enumerate(names):
        out[name] = values[:, i]
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(out, "vertex")], text=False, byte_order="<").write(buffer)
    return buffer.getvalue()


def make_tiny(n_gaussians: int | None = None, seed: int = 0) -> TinyLam:
    """A tiny LAM avatar: 16-vertex sheet, 3 ARKit morph targets, one Gaussian per vertex (or ``n_gaussians``)."""
    rng = np.random.default_rng(seed)
    positions, faces = _grid()
    n = len(positions)
    jaw = np.zeros((n, 3), np.float32)
    jaw[:4, 1] = -0.01  # bottom row drops 1 cm
    blink = np.zeros((n, 3), np.float32)
    blink[12:, 1] = -0.004
    smile = np.zeros((n, 3), np.float32)
    smile[[4, 7], 1] = 0.003
    smile[[4, 7], 0] = [-0.002, 0.002]
    targets = {"eyeBlinkLeft": blink, "jawOpen": jaw, "mouthSmileLeft": smile}
    m = n if n_gaussians is None else n_gaussians
    offsets = rng.normal(scale=0.002, size=(m, 3)).astype(np.float32)
    rgb = rng.uniform(0, 1, (m, 3)).astype(np.float32)
    opacity = rng.normal(size=m).astype(np.float32)
    scales = rng.uniform(-7, -5, (m, 3)).astype(np.float32)
    q = rng.normal(size=(m, 4))
    quats = (q / np.linalg.norm(q, axis=1, keepdims=True)).astype(np.float32)
    skin = build_glb(positions, faces, targets)
    ply = build_offset_ply(offsets, rgb, opacity, scales, quats)
    return TinyLam(positions, faces, targets, offsets, rgb, opacity, scales, quats, skin, ply)


def write_zip(path: Path, members: dict[str, bytes]) -> Path:
    """A .zip with the given members (names as written, folders included)."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def mac_members(tiny: TinyLam, top: str = "tiny") -> dict[str, bytes]:
    """The tiny avatar as a Mac makes the archive: a top folder, __MACOSX/ and .DS_Store entries, extra files."""
    return {
        f"{top}/": b"",
        f"__MACOSX/._{top}": b"\x00\x05\x16\x07junk",
        f"{top}/.DS_Store": b"\x00\x00\x00\x01Bud1",
        f"__MACOSX/{top}/._.DS_Store": b"junk",
        f"{top}/skin.glb": tiny.skin,
        f"__MACOSX/{top}/._skin.glb": b"junk",
        f"{top}/offset.ply": tiny.offset_ply,
        f"__MACOSX/{top}/._offset.ply": b"junk",
        f"{top}/animation.glb": b"not read",
        f"{top}/vertex_order.json": json.dumps(list(range(len(tiny.positions)))).encode(),
    }


def clip_json(names: list[str], frames: list[list[float]]) -> bytes:
    """An ARKit clip document."""
    return json.dumps({"names": names, "frames": [{"weights": w, "time": i / 30} for i, w in enumerate(frames)]}).encode()


@pytest.fixture(scope="session")
def tiny() -> TinyLam:
    return make_tiny()


@pytest.fixture
def tiny_zip(tmp_path: Path, tiny: TinyLam) -> Path:
    return write_zip(tmp_path / "tiny.zip", mac_members(tiny))
