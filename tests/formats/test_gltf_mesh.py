"""The glTF head mesh (LAM's skin.glb): positions, triangles and morph targets (dense and sparse) of tiny and real heads."""

from __future__ import annotations

import zipfile

import numpy as np
import pygltflib
import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.gltf_mesh import read_head_mesh
from tests.lam.conftest import HEADS, TinyLam, build_glb, make_tiny, realdata_path


@pytest.fixture(scope="module")
def tiny() -> TinyLam:
    return make_tiny()


def test_tiny_glb_positions_faces_and_targets(tiny: TinyLam) -> None:
    mesh = read_head_mesh(tiny.skin, "tiny/skin.glb")
    np.testing.assert_array_equal(mesh.positions, tiny.positions)  # read through a byteStride-24 view
    np.testing.assert_array_equal(mesh.faces, tiny.faces)
    assert mesh.target_names == list(tiny.targets)
    for delta, expected in zip(mesh.deltas, tiny.targets.values(), strict=True):  # dense, sparse, sparse over a base
        np.testing.assert_array_equal(delta, expected)


def test_node_transform_applies_to_unskinned_meshes(tiny: TinyLam) -> None:
    gltf = pygltflib.GLTF2.load_from_bytes(tiny.skin)
    gltf.nodes[0].translation = [0.0, 1.0, 0.0]
    gltf.nodes[0].scale = [2.0, 2.0, 2.0]
    mesh = read_head_mesh(b"".join(gltf.save_to_bytes()), "moved.glb")
    np.testing.assert_allclose(mesh.positions, tiny.positions * 2 + [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(mesh.deltas[1], tiny.targets["jawOpen"] * 2, atol=1e-7)


def test_unreadable_glb_names_the_file() -> None:
    with pytest.raises(AvatarInputError, match=r"broken\.glb.*glb.*binary glTF"):
        read_head_mesh(b"glTF\x02\x00\x00\x00garbage", "broken.glb")


def test_truncated_buffer_is_refused(tiny: TinyLam) -> None:
    gltf = pygltflib.GLTF2.load_from_bytes(tiny.skin)
    gltf.set_binary_blob(gltf.binary_blob()[:100])
    gltf.buffers[0].byteLength = 100
    with pytest.raises(AvatarInputError, match=r"short\.glb.*POSITION.*too short"):
        read_head_mesh(b"".join(gltf.save_to_bytes()), "short.glb")


def test_face_indices_out_of_range_are_refused() -> None:
    positions = np.zeros((3, 3), np.float32) + [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    data = build_glb(positions, np.array([[0, 1, 5]]), {"jawOpen": np.zeros((3, 3), np.float32)})
    with pytest.raises(AvatarInputError, match=r"indices.*0\.\.2"):
        read_head_mesh(data, "bad.glb")


def _dense_decode(gltf: pygltflib.GLTF2, blob: bytes, index: int) -> np.ndarray:
    """An independent decode of one float VEC3 accessor from its layout: base view (or zeros), then sparse rows."""
    acc = gltf.accessors[index]
    out = np.zeros((acc.count, 3), np.float32)
    if acc.bufferView is not None:
        view = gltf.bufferViews[acc.bufferView]
        out[:] = np.frombuffer(blob, "<f4", acc.count * 3, (view.byteOffset or 0) + (acc.byteOffset or 0)).reshape(-1, 3)
    if acc.sparse is not None:
        iv, vv = gltf.bufferViews[acc.sparse.indices.bufferView], gltf.bufferViews[acc.sparse.values.bufferView]
        kind = {5121: "<u1", 5123: "<u2", 5125: "<u4"}[acc.sparse.indices.componentType]
        ids = np.frombuffer(blob, kind, acc.sparse.count, (iv.byteOffset or 0) + (acc.sparse.indices.byteOffset or 0))
        values = np.frombuffer(blob, "<f4", acc.sparse.count * 3, (vv.byteOffset or 0) + (acc.sparse.values.byteOffset or 0))
        out[ids.astype(int)] = values.reshape(-1, 3)
    return out


@pytest.mark.parametrize("head", sorted(HEADS))
def test_real_skin_glb(head: str) -> None:
    path = realdata_path(HEADS[head])
    with zipfile.ZipFile(path) as archive:
        data = archive.read(f"{head}/skin.glb")
    mesh = read_head_mesh(data, f"{path}/{head}/skin.glb")
    assert mesh.positions.shape == (20018, 3) and mesh.faces.shape == (39904, 3)
    assert len(mesh.target_names) == 51 and {"jawOpen", "eyeBlinkLeft", "browInnerUp"} <= set(mesh.target_names)
    assert len(np.unique(mesh.faces)) == 20018  # every vertex is on a triangle
    # metres, y up, the head 1.5-1.8 m above the floor, face towards +z
    low, high = mesh.positions.min(0), mesh.positions.max(0)
    assert 1.4 < low[1] < 1.55 and 1.75 < high[1] < 1.85 and high[1] - low[1] < 0.4
    nose = mesh.positions[np.argmax(mesh.positions[:, 2])]
    assert abs(nose[0] - (low[0] + high[0]) / 2) < 0.01 and 1.55 < nose[1] < 1.7  # the front-most point is the nose
    gltf = pygltflib.GLTF2.load_from_bytes(data)
    targets = gltf.meshes[0].primitives[0].targets
    sparse = [gltf.accessors[t["POSITION"]].sparse is not None for t in targets]
    assert sum(sparse) >= 46  # LAM stores (most) morph targets sparse: no bufferView, only the moved vertices
    for m, target in enumerate(targets):
        expected = _dense_decode(gltf, gltf.binary_blob(), target["POSITION"])
        np.testing.assert_array_equal(mesh.deltas[m], expected)
        assert np.abs(mesh.deltas[m]).max() > 1e-4, mesh.target_names[m]  # every target moves something
    jaw = mesh.deltas[mesh.target_names.index("jawOpen")]
    assert 0.03 < np.abs(jaw).max() < 0.06  # the jaw opens by ~4.4 cm
    assert jaw[:, 1].min() < -0.02  # downwards
