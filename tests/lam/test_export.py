"""``write_lam``: edited avatars back into LAM archives, read back by the project's own reader at every timestep."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pygltflib
import pytest
from plyfile import PlyData

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.gltf_mesh import COMPONENT_DTYPES
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from faceparts_pipeline.lam.export import HIDDEN_LOGIT, MORPH_TEXELS, check_limits, write_lam
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.transfer import merge_segment
from tests.lam.conftest import (
    CLIP,
    _grid,
    build_glb,
    build_offset_ply,
    mac_members,
    make_tiny,
    realdata_path,
    write_zip,
)

TOLERANCE_M = 1e-5  # the bar for the round trip
GROUND_TRUTH = Path(__file__).resolve().parents[2] / "ground_truth" / "real_heads"


def _members(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _positions_per_timestep(table: pd.DataFrame, rig: Rig) -> np.ndarray:
    return np.stack([globalize(table, rig, t)[gt.POSITION].to_numpy(np.float64) for t in range(rig.num_timesteps)])


def _assert_round_trip(edited: pd.DataFrame, rig: Rig, path) -> tuple[pd.DataFrame, Rig]:
    """The archive at ``path`` reads back to the edited avatar's world positions at every timestep of the rig."""
    back, back_rig = read_lam(path, timesteps=rig.num_timesteps)
    assert len(back) == len(edited)
    np.testing.assert_array_equal(back_rig.faces, rig.faces)
    error = np.abs(_positions_per_timestep(back, back_rig) - _positions_per_timestep(edited, rig)).max()
    assert error < TOLERANCE_M, f"read back {error:.2e} m off"
    return back, back_rig


def _check_skin(skin: bytes, vertices: int) -> pygltflib.GLTF2:
    """Every per-vertex accessor holds ``vertices`` rows, sparse indices ascend, POSITION's bounds are its data's."""
    gltf = pygltflib.GLTF2.load_from_bytes(skin)
    primitive = gltf.meshes[0].primitives[0]
    blob = gltf.binary_blob()
    position = gltf.accessors[primitive.attributes.POSITION]
    assert position.count == vertices
    view = gltf.bufferViews[position.bufferView]
    data = np.frombuffer(blob, "<f4", count=3 * vertices, offset=view.byteOffset).reshape(-1, 3)
    np.testing.assert_allclose(position.min, data.min(0), rtol=0, atol=1e-7)
    np.testing.assert_allclose(position.max, data.max(0), rtol=0, atol=1e-7)
    for target in primitive.targets:
        accessor = gltf.accessors[target["POSITION"]]
        assert accessor.count == vertices
        if accessor.sparse is not None:
            indices = accessor.sparse.indices
            ids = np.frombuffer(
                blob,
                COMPONENT_DTYPES[indices.componentType],
                count=accessor.sparse.count,
                offset=gltf.bufferViews[indices.bufferView].byteOffset,
            )
            assert (np.diff(ids.astype(np.int64)) > 0).all() and ids.max() < vertices
    return gltf


def _tiny_transfer(tmp_path):
    """A part of a second tiny avatar (same topology) moved onto the tiny one, replacing its Gaussians there."""
    target_zip = write_zip(tmp_path / "tiny.zip", mac_members(make_tiny(seed=0)))
    other_zip = write_zip(tmp_path / "other.zip", mac_members(make_tiny(seed=1), top="other"))
    target, rig = read_lam(target_zip, timesteps=6)
    other, _ = read_lam(other_zip, timesteps=6)
    part = gt.with_attrs(other[other[gt.BINDING].isin([0, 1, 7])].reset_index(drop=True), other)
    result = merge_segment(target, part, "replacement", n=0)
    assert (~result.kept).sum() > 0 and len(result.transferred) > 0  # the case has both: new and dropped Gaussians
    return target_zip, target, rig, result


def test_a_transfer_becomes_new_vertices_and_reads_back_at_every_timestep(tmp_path):
    target_zip, target, rig, result = _tiny_transfer(tmp_path)
    data = write_lam(result.merged, rig, target_zip.read_bytes(), str(target_zip), name="edited")
    members = _members(data)
    folders = [n for n in members if n.endswith("/")]
    assert folders == ["edited/"]  # LAM's renderer takes the last folder entry as the avatar
    assert {"edited/skin.glb", "edited/offset.ply", "edited/animation.glb", "edited/vertex_order.json"} <= set(members)
    assert not any("__MACOSX" in n or ".DS_Store" in n for n in members)
    added, dropped = len(result.transferred), int((~result.kept).sum())
    vertices = len(target) + added
    gltf = _check_skin(members["edited/skin.glb"], vertices)
    marks = gltf.meshes[0].extras["faceparts_export"]
    assert marks["first_appended_vertex"] == len(target) and len(marks["appended_vertex_faces"]) == added
    assert len(marks["hidden_vertices"]) == dropped
    rows = PlyData.read(io.BytesIO(members["edited/offset.ply"]))["vertex"].data
    assert len(rows) == vertices  # one Gaussian per vertex, or LAM's renderer fails
    np.testing.assert_array_equal(rows["opacity"][marks["hidden_vertices"]], HIDDEN_LOGIT)
    order = json.loads(members["edited/vertex_order.json"])
    assert sorted(order) == list(range(vertices))
    out = tmp_path / "edited.zip"
    out.write_bytes(data)
    back, _ = _assert_round_trip(result.merged, rig, out)
    np.testing.assert_allclose(back[gt.OPACITY], result.merged[gt.OPACITY], atol=1e-6)


def test_an_unedited_avatar_comes_back_bit_for_bit_and_a_second_export_adds_nothing(tmp_path, tiny_zip):
    table, rig = read_lam(tiny_zip, timesteps=4)
    first = tmp_path / "again.zip"
    first.write_bytes(write_lam(table, rig, tiny_zip.read_bytes(), str(tiny_zip)))
    back, back_rig = _assert_round_trip(table, rig, first)
    pd.testing.assert_frame_equal(back, table, check_like=False, atol=1e-7, rtol=0, check_exact=False)
    _, target, rig6, result = _tiny_transfer(tmp_path)
    edited = tmp_path / "edited.zip"
    edited.write_bytes(write_lam(result.merged, rig6, (tmp_path / "tiny.zip").read_bytes()))
    table2, rig2 = read_lam(edited, timesteps=6)
    again = write_lam(table2, rig2, edited.read_bytes(), str(edited))
    assert len(PlyData.read(io.BytesIO(_members(again)["tiny/offset.ply"]))["vertex"].data) == rig2.num_vertices
    (tmp_path / "twice.zip").write_bytes(again)
    _assert_round_trip(result.merged, rig6, tmp_path / "twice.zip")


def test_past_65535_vertices_the_sparse_indices_widen_to_uint32(tmp_path):
    positions, faces = _grid(256)  # 65,536 vertices: indices 0..65535 still fit uint16, one more does not
    jaw = np.zeros_like(positions)
    jaw[-300:, 1] = -0.01
    rng = np.random.default_rng(3)
    n = len(positions)
    q = rng.normal(size=(n, 4))
    ply = build_offset_ply(
        rng.normal(scale=1e-4, size=(n, 3)),
        rng.uniform(0, 1, (n, 3)),
        rng.normal(size=n),
        rng.uniform(-9, -8, (n, 3)),
        q / np.linalg.norm(q, axis=1, keepdims=True),
    )
    skin = build_glb(positions, faces, {"eyeBlinkLeft": jaw, "jawOpen": jaw, "mouthSmileLeft": jaw})
    big = write_zip(tmp_path / "big.zip", {"big/": b"", "big/skin.glb": skin, "big/offset.ply": ply, "big/animation.glb": b"x"})
    table, rig = read_lam(big, timesteps=2)
    part = gt.with_attrs(table[table[gt.BINDING] == faces.shape[0] - 1].reset_index(drop=True), table)
    merged = merge_segment(table, part, "overlap", o=0.5).merged
    out = tmp_path / "wide.zip"
    out.write_bytes(write_lam(merged, rig, big.read_bytes(), str(big)))
    gltf = _check_skin(_members(out.read_bytes())["big/skin.glb"], n + len(part))
    sparse = gltf.accessors[gltf.meshes[0].primitives[0].targets[1]["POSITION"]].sparse  # the builder's sparse target
    assert sparse.indices.componentType == pygltflib.UNSIGNED_INT
    _assert_round_trip(merged, rig, out)


def test_limits_and_bad_requests_are_refused_with_what_was_expected(tmp_path, tiny_zip):
    check_limits(161_319, 51, "ok")  # LAM's own heads: 20,018 vertices, 51 targets; the bound is 161,319
    with pytest.raises(AvatarInputError, match=r"at most 161319 vertices.*x 52 <= 8388608.*needs 161320"):
        check_limits(161_320, 51, "big")
    assert MORPH_TEXELS == 4096 * 2048
    table, rig = read_lam(tiny_zip, timesteps=2)
    archive = tiny_zip.read_bytes()
    not_lam = write_zip(tmp_path / "plain.zip", {"scene/point_cloud.ply": b"ply"}).read_bytes()
    with pytest.raises(AvatarInputError, match=r"plain.zip, field 'skin.glb'.*missing member"):
        write_lam(table, rig, not_lam, "plain.zip")
    with pytest.raises(AvatarInputError, match=r"field 'archive'.*expected a LAM avatar .zip"):
        write_lam(table, rig, b"not a zip", "notes.txt")
    with pytest.raises(AvatarInputError, match=r"binding_0.*rigged"):
        write_lam(table.drop(columns=gt.BINDING), rig, archive, "tiny.zip")
    other = Rig(faces=rig.faces[:-1], vertices=rig.vertices)
    with pytest.raises(AvatarInputError, match=r"field 'faces'.*16 vertices / 18 triangles.*17 triangles"):
        write_lam(table, other, archive, "tiny.zip")
    no_animation = {k: v for k, v in mac_members(make_tiny()).items() if not k.endswith("animation.glb")}
    with pytest.raises(AvatarInputError, match=r"animation.glb.*renderer needs it"):
        write_lam(table, rig, write_zip(tmp_path / "a.zip", no_animation).read_bytes(), "a.zip")


def test_the_goatee_of_p2_1_onto_nyx_reads_back_at_every_timestep_of_the_rig(tmp_path):
    """The issue's case: p2-1's goatee (its hand-made ground truth's ``beard``) onto nyx, 20 timesteps of the clip."""
    nyx_zip, p21_zip, clip = realdata_path("lam_nyx.zip"), realdata_path("lam_p2-1.zip"), realdata_path(CLIP)
    nyx, rig = read_lam(nyx_zip, clip)
    p21, _ = read_lam(p21_zip, clip)
    labels = pd.read_parquet(GROUND_TRUTH / "lam_p2-1.parquet")
    goatee = gt.with_attrs(p21.iloc[labels.loc[labels["part"] == "beard", "gaussian"]].reset_index(drop=True), p21)
    result = merge_segment(nyx, goatee, "replacement", n=2)
    out = tmp_path / "nyx_goatee.zip"
    out.write_bytes(write_lam(result.merged, rig, nyx_zip.read_bytes(), str(nyx_zip), name="nyx_goatee"))
    members = _members(out.read_bytes())
    _check_skin(members["nyx_goatee/skin.glb"], rig.num_vertices + len(goatee))
    back, back_rig = read_lam(out, clip)
    assert back_rig.num_timesteps == rig.num_timesteps == 20
    error = np.abs(_positions_per_timestep(back, back_rig) - _positions_per_timestep(result.merged, rig)).max()
    assert error < TOLERANCE_M, f"read back {error:.2e} m off"
