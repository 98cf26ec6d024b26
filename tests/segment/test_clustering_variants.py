"""Clustering variants: surface components, eps from spacing, noise attach / keep / drop, fallback without a rig."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.parameters import SettingsError, from_mapping
from faceparts_pipeline.pipelines.segment.nodes import cluster_segments, segment_metrics
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.cluster import NOISE, ClusteringSettings, cluster_channels, knee_eps, spacing_eps
from faceparts_pipeline.segment.surface import auto_rings, face_adjacency, face_reach, face_step, surface_components

REALDATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "realdata"


def _grid_sheet(n: int, spacing: float, origin: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """A flat n x n vertex grid in the xy-plane: vertices (n*n, 3) and its triangles (2 (n-1)^2, 3)."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    vertices = np.stack([i.ravel() * spacing, j.ravel() * spacing, np.zeros(n * n)], axis=1) + origin
    a = (i[:-1, :-1] * n + j[:-1, :-1]).ravel()
    faces = np.concatenate([np.stack([a, a + n, a + 1], 1), np.stack([a + 1, a + n, a + n + 1], 1)])
    return vertices, faces


def _gaussians_on(vertices: np.ndarray, faces: np.ndarray, per_face: int, rng: np.random.Generator):
    """``per_face`` points uniformly on every triangle, with the triangle each is bound to."""
    binding = np.repeat(np.arange(len(faces)), per_face)
    u, v = rng.random(len(binding)), rng.random(len(binding))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    tri = vertices[faces[binding]]
    return tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0]), binding


@pytest.fixture
def lip_gap():
    """Two lips: 2 cm x 2 cm sheets of one channel, 0.8 mm apart in space, sharing no vertex."""
    rng = np.random.default_rng(0)
    upper_v, upper_f = _grid_sheet(11, 0.002, (0.0, 0.0, 0.0))
    lower_v, lower_f = _grid_sheet(11, 0.002, (0.0, 0.0, 0.0008))
    vertices = np.concatenate([upper_v, lower_v])
    faces = np.concatenate([upper_f, lower_f + len(upper_v)])
    xyz, binding = _gaussians_on(vertices, faces, 4, rng)
    truth = (binding >= len(upper_f)).astype(int)
    return xyz, binding, faces, vertices, truth


def _parts_found(cluster: np.ndarray, truth: np.ndarray) -> int:
    """How many true parts are each one whole cluster of their own."""
    whole = 0
    for part in np.unique(truth):
        ids = np.unique(cluster[truth == part])
        if len(ids) == 1 and ids[0] != NOISE and (cluster == ids[0]).sum() == (truth == part).sum():
            whole += 1
    return whole


def test_surface_separates_parts_that_touch_in_space_and_dbscan_merges_them(lip_gap):
    xyz, binding, faces, vertices, truth = lip_gap
    channels = np.zeros(len(xyz), dtype=np.int32)
    dbscan = cluster_channels(xyz, channels, "auto", 10, method="dbscan", noise="drop")
    mesh = {"binding": binding, "faces": faces, "vertices": vertices, "whole_pieces": False}  # the graph alone
    surface = cluster_channels(xyz, channels, "auto", 10, method="surface", noise="drop", **mesh)
    at_same_eps = cluster_channels(xyz, channels, "auto", 10, method="surface", noise="drop", surface_radius="eps", **mesh)
    assert surface.method == "surface" and dbscan.method == "dbscan"
    assert len(np.unique(dbscan.cluster[dbscan.cluster >= 0])) == 1  # the lips merge across the 0.8 mm gap
    assert _parts_found(surface.cluster, truth) == 2 and not surface.was_noise.any()
    assert at_same_eps.eps == dbscan.eps  # the same radius, and still the two lips apart
    assert _parts_found(at_same_eps.cluster, truth) == 2


def test_face_adjacency_and_rings():
    vertices, faces = _grid_sheet(6, 0.001, (0, 0, 0))  # 50 triangles, 1 mm grid
    one = face_adjacency(faces)
    two = face_reach(one, np.arange(len(faces)), 2)
    shares = lambda f, g: bool(set(faces[f]) & set(faces[g]))  # noqa: E731
    for f in range(len(faces)):
        assert set(one[f].indices) == {g for g in range(len(faces)) if shares(f, g)}
        assert set(two[f].indices) == {h for g in one[f].indices for h in one[g].indices}
    # components under min_size become noise; the rest are numbered largest first
    far = int(np.argmax(np.linalg.norm(vertices[faces].mean(axis=1), axis=1)))  # the corner opposite face 0
    labels = surface_components(np.array([0, 0, 0, far, far]), one, min_size=3)
    np.testing.assert_array_equal(labels, [0, 0, 0, NOISE, NOISE])
    assert surface_components(np.array([0, 0, 0, far, far]), one, min_size=3, rings=20).tolist() == [0] * 5
    # auto rings: one Gaussian on every face -> its 10th neighbour is about 1.5 steps away; on every 4th face, farther
    step = face_step(faces, vertices, one)
    centres = vertices[faces].mean(axis=1)
    assert auto_rings(centres, 10, step) == 2
    assert auto_rings(centres[::4], 10, step) > 2


def test_the_core_rule_cuts_a_thin_bridge_that_components_follow():
    vertices, faces = _grid_sheet(30, 0.001, (0.0, 0.0, 0.0))
    centres = vertices[faces].mean(axis=1)
    left, right = centres[:, 0] < 0.010, centres[:, 0] > 0.019
    bridge = ~left & ~right & (np.abs(centres[:, 1] - 0.0145) < 0.0006)  # one face wide: a line of stubble
    chosen = np.flatnonzero(left | right | bridge)
    xyz, binding = _gaussians_on(vertices, faces[chosen], 1, np.random.default_rng(0))
    binding = chosen[binding]
    channels = np.zeros(len(xyz), dtype=np.int32)
    mesh = {"binding": binding, "faces": faces, "vertices": vertices, "method": "surface", "noise": "drop"}
    joined = cluster_channels(xyz, channels, min_samples=10, **mesh)
    cut = cluster_channels(xyz, channels, min_samples=10, surface_core=True, **mesh)
    assert joined.rings == {0: 2} and cut.rings == {0: 2}
    assert len(np.unique(joined.cluster)) == 1
    side = np.where(left[binding], 0, np.where(right[binding], 1, 2))
    assert len(np.unique(cut.cluster[cut.cluster >= 0])) == 2
    for s in (0, 1):  # each block whole and on its own; the bridge's middle is noise, its ends border points
        assert len(np.unique(cut.cluster[side == s])) == 1
    assert cut.cluster[side == 0][0] != cut.cluster[side == 1][0]
    assert cut.was_noise[side == 2].any() and not cut.was_noise[side < 2].any()


def test_eps_auto_follows_each_channels_spacing_and_keeps_a_sparse_part_whole():
    dense, _ = _grid_sheet(40, 0.001, (0.0, 0.0, 0.0))  # 1600 Gaussians, 1 mm apart
    sparse, _ = _grid_sheet(20, 0.0018, (0.08, 0.0, 0.0))  # 400 Gaussians, 1.8 mm apart, 4 cm away
    xyz = np.concatenate([dense, sparse])
    truth = np.repeat([0, 1], [len(dense), len(sparse)])
    channels = np.zeros(len(xyz), dtype=np.int32)
    result = cluster_channels(xyz, channels, "auto", 10, method="dbscan", noise="drop")
    assert _parts_found(result.cluster, truth) == 2 and not result.was_noise.any()
    assert result.eps[0] == pytest.approx(spacing_eps(xyz, 10))
    # the rule is the documented one: 2 x the median distance to the 10th neighbour (itself counted): 2 x 2 mm
    assert spacing_eps(dense, 10) == pytest.approx(0.004, rel=1e-6)
    # the same two parts scaled 10x (a centimetre avatar): eps scales with them, the parts stay whole
    scaled = cluster_channels(xyz * 10, channels, "auto", 10, method="dbscan", noise="drop")
    assert _parts_found(scaled.cluster, truth) == 2 and scaled.eps[0] == pytest.approx(10 * result.eps[0])
    # the former rule is still there under its own name
    knee = cluster_channels(xyz, channels, "knee", 10, method="dbscan", noise="drop")
    assert knee.eps[0] == pytest.approx(knee_eps(xyz, 10))


def _blobs_with_noise(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    a = rng.normal(0, 0.002, (300, 3))
    b = rng.normal(0, 0.002, (300, 3)) + [0.05, 0, 0]
    c = rng.normal(0, 0.002, (200, 3)) + [0.0, 0.05, 0]  # a second channel
    noise = rng.uniform(-0.1, 0.1, (60, 3))
    channels = np.array([0] * 600 + [1] * 200 + [0] * 30 + [1] * 30)
    return np.concatenate([a, b, c, noise]), channels


def test_noise_attach_keep_and_drop_lose_no_gaussian_and_report_the_same_noise():
    xyz, channels = _blobs_with_noise(np.random.default_rng(4))
    drop = cluster_channels(xyz, channels, 0.004, 10, method="dbscan", noise="drop")
    attach = cluster_channels(xyz, channels, 0.004, 10, method="dbscan", noise="attach")
    keep = cluster_channels(xyz, channels, 0.004, 10, method="dbscan", noise="keep")
    noise = drop.cluster == NOISE
    assert 0.05 < noise.mean() < 0.2
    for result in (drop, attach, keep):  # the reported noise is the same whatever becomes of it
        np.testing.assert_array_equal(result.was_noise, noise)
    assert (attach.cluster >= 0).all() and (keep.cluster >= 0).all()
    np.testing.assert_array_equal(attach.cluster[~noise], drop.cluster[~noise])
    np.testing.assert_array_equal(keep.cluster[~noise], drop.cluster[~noise])
    for channel in (0, 1):
        mine = channels == channel
        clustered = np.flatnonzero(mine & ~noise)
        lost = np.flatnonzero(mine & noise)
        _, nearest = cKDTree(xyz[clustered]).query(xyz[lost])  # attached to the nearest clustered Gaussian of its channel
        np.testing.assert_array_equal(attach.cluster[lost], drop.cluster[clustered[nearest]])
        assert set(keep.cluster[lost]) == {drop.cluster[clustered].max() + 1}  # one explicit noise segment


def test_the_node_reports_noise_before_attachment_and_keeps_every_gaussian(lip_gap):
    xyz, binding, faces, vertices, _ = lip_gap
    xyz = np.concatenate([xyz, [[0.1, 0.1, 0.1], [0.1, 0.1, 0.1005]]])  # two strays on a lone triangle
    binding = np.concatenate([binding, [len(faces), len(faces)]])
    vertices = np.concatenate([vertices, [[0.1, 0.1, 0.1], [0.1, 0.11, 0.1], [0.11, 0.1, 0.1]]])
    faces = np.concatenate([faces, [[len(vertices) - 3, len(vertices) - 2, len(vertices) - 1]]])
    rig = Rig(faces=faces, vertices=vertices[None].astype(np.float32))
    columns = {name: np.zeros(len(xyz)) for name in gt.float_columns(0)}
    columns.update({"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], gt.BINDING: binding})
    table = gt.make_table(columns, avatar_id="lips", sh_degree=0, frame="global")
    channels = pd.DataFrame({"channel": np.zeros(len(xyz), dtype=np.int64)})
    dbscan = {"method": "surface", "min_samples": 10, "noise": "attach", "whole_pieces": False}
    params = {"dbscan": dbscan, "split": {"enabled": False}}
    no_regions = pd.DataFrame({"region": [""] * len(table)})  # regions play no part here
    clusters = cluster_segments(table, channels, rig, table, no_regions, params)
    assert (clusters["cluster"] >= 0).all() and clusters["was_noise"].sum() == 2
    assert clusters["cluster"].nunique() == 2  # the lips; the strays joined the nearer one
    history = pd.DataFrame({"epoch": [0], "loss": [1.0]})
    metrics = segment_metrics(history, clusters, pd.DataFrame({"segment_id": ["c0_s0", "c0_s1"]}), {})
    assert metrics["noise_fraction"]["value"] == pytest.approx(2 / len(xyz))
    dropped = cluster_segments(table, channels, rig, table, no_regions, {**params, "dbscan": {**dbscan, "noise": "drop"}})
    assert (dropped["cluster"] == NOISE).sum() == 2


def test_a_separate_mesh_piece_is_one_segment_whatever_its_channels(lip_gap):
    xyz, binding, faces, vertices, truth = lip_gap
    xyz, binding, truth = xyz[:500], binding[:500], truth[:500]  # the upper lip, its own piece of the mesh
    head_v, head_f = _grid_sheet(21, 0.002, (0.0, 0.05, 0.0))  # a larger piece: the head
    head_xyz, head_binding = _gaussians_on(head_v, head_f, 2, np.random.default_rng(1))
    xyz = np.concatenate([xyz, head_xyz])
    binding = np.concatenate([binding, head_binding + len(faces)])
    faces = np.concatenate([faces, head_f + len(vertices)])
    vertices = np.concatenate([vertices, head_v])
    channels = np.where(np.arange(len(xyz)) < 500, np.arange(len(xyz)) % 3 == 0, np.arange(len(xyz)) % 2).astype(np.int32)
    mesh = {"binding": binding, "faces": faces, "vertices": vertices}
    split = cluster_channels(xyz, channels, min_samples=10, whole_pieces=False, **mesh)
    whole = cluster_channels(xyz, channels, min_samples=10, **mesh)
    lip = np.arange(len(xyz)) < 500
    assert len({(c, k) for c, k in zip(split.channel[lip], split.cluster[lip], strict=True)}) >= 2  # split by channel
    assert len({(c, k) for c, k in zip(whole.channel[lip], whole.cluster[lip], strict=True)}) == 1  # one segment
    assert set(whole.channel[lip]) == {0}  # filed under the piece's majority channel (2/3 of it)
    np.testing.assert_array_equal(whole.channel[~lip], channels[~lip])  # the head keeps its channels ...
    np.testing.assert_array_equal(whole.was_noise[~lip], split.was_noise[~lip])  # ... and its noise
    assert not whole.was_noise[lip].any()  # a piece is whole by the mesh, not by density: none of it is noise
    assert not np.isin(whole.cluster[lip & (whole.channel == 0)], whole.cluster[~lip & (whole.channel == 0)]).any()


def test_plain_3dgs_without_binding_falls_back_to_dbscan(lip_gap, caplog):
    xyz, *_ = lip_gap
    channels = np.zeros(len(xyz), dtype=np.int32)
    with caplog.at_level(logging.INFO, logger="faceparts_pipeline.segment.cluster"):
        result = cluster_channels(xyz, channels, "auto", 10, method="surface", noise="drop")
    assert "falling back to dbscan" in caplog.text
    assert result.method == "dbscan"
    np.testing.assert_array_equal(
        result.cluster, cluster_channels(xyz, channels, "auto", 10, method="dbscan", noise="drop").cluster
    )
    columns = {name: np.zeros(len(xyz)) for name in gt.float_columns(0)}
    columns.update({"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]})
    plain = gt.make_table(columns, avatar_id="plain", sh_degree=0, frame="global")
    no_regions = pd.DataFrame({"region": [""] * len(plain)})
    clusters = cluster_segments(
        plain, pd.DataFrame({"channel": channels}), None, plain, no_regions, {"dbscan": {"method": "surface"}}
    )
    np.testing.assert_array_equal(clusters["was_noise"], result.was_noise)
    assert clusters["eps"].notna().all()


def test_surface_on_the_tiny_demo_avatar_keeps_eyes_off_the_lids(tiny_avatar):
    table, rig = tiny_avatar.gaussians, tiny_avatar.rig
    truth = tiny_avatar.ground_truth["part"].astype(str).to_numpy()
    face = np.isin(truth, ["skin", "left_eye", "right_eye"])
    xyz = globalize(table, rig, 0)[gt.POSITION].to_numpy(np.float64)[face]
    binding = table[gt.BINDING].to_numpy()[face]
    channels = np.zeros(face.sum(), dtype=np.int32)  # skin and both eyes in one channel
    mesh = {"binding": binding, "faces": rig.faces, "vertices": rig.vertices[0], "whole_pieces": False}  # the graph alone
    surface = cluster_channels(xyz, channels, method="surface", noise="drop", **mesh)
    dbscan = cluster_channels(xyz, channels, method="dbscan", noise="drop")
    parts = {p: truth[face] == p for p in ("left_eye", "right_eye", "skin")}
    assert surface.rings[0] > 2  # 3000 Gaussians on 26k faces: the reach grows with the spacing ...
    assert all(len(np.unique(surface.cluster[m])) == 1 for m in parts.values())  # ... so each part is whole ...
    assert len({int(surface.cluster[m][0]) for m in parts.values()}) == 3  # ... and apart
    skin = np.bincount(dbscan.cluster[parts["skin"] & (dbscan.cluster >= 0)]).argmax()
    # in space an eye touches its lids: DBSCAN puts both eyes into the skin's cluster
    assert all(np.bincount(dbscan.cluster[m & (dbscan.cluster >= 0)]).argmax() == skin for m in parts.values())


def test_real_lam_mesh_keeps_its_eyeballs_apart():
    if not (REALDATA / "lam_p2-1.zip").exists():
        pytest.skip(f"real LAM heads not found at {REALDATA} (../shared/realdata beside the project)")
    lam = pytest.importorskip("faceparts_pipeline.lam")
    table, rig = lam.read_lam(REALDATA / "lam_p2-1.zip", timesteps=1)
    xyz = globalize(table, rig, 0)[gt.POSITION].to_numpy(np.float64)
    channels = np.zeros(len(xyz), dtype=np.int32)
    mesh = {"binding": table[gt.BINDING].to_numpy(), "faces": rig.faces, "vertices": rig.vertices[0], "whole_pieces": False}
    surface = cluster_channels(xyz, channels, method="surface", noise="drop", **mesh)
    assert sorted(np.bincount(surface.cluster), reverse=True) == [15662, 2178, 2178]  # head and two eyeballs, nothing lost
    knee = cluster_channels(xyz, channels, "knee", method="dbscan", noise="drop")
    assert np.bincount(knee.cluster[knee.cluster >= 0]).max() > 15662 + 2178  # eps at the knee joins eyes and lids


def test_clustering_settings_are_validated():
    def dbscan(block: dict) -> ClusteringSettings:
        return from_mapping(ClusteringSettings, block, "parameters_segment.yml", "segment.dbscan")

    with pytest.raises(SettingsError, match="parameters_segment.yml: segment.dbscan.method: expected one of 'dbscan'"):
        dbscan({"method": "kmeans"})
    with pytest.raises(SettingsError, match="segment.dbscan.noise"):
        dbscan({"noise": "ignore"})
    with pytest.raises(SettingsError, match="segment.dbscan.eps"):
        dbscan({"eps": "elbow"})
    with pytest.raises(SettingsError, match="segment.dbscan.surface_rings"):
        dbscan({"surface_rings": 0})
    with pytest.raises(SettingsError, match="segment.dbscan.surface_radius"):
        dbscan({"surface_radius": -0.01})
    with pytest.raises(SettingsError, match="segment.dbscan.surface_core"):
        dbscan({"surface_core": True, "surface_radius": "eps"})
    with pytest.raises(SettingsError, match="segment.dbscan.whole_pieces"):
        dbscan({"whole_pieces": "yes"})
    with pytest.raises(AvatarInputError, match="binding_0"):
        cluster_channels(np.zeros((20, 3)), np.zeros(20, int), binding=np.full(20, 5), faces=np.array([[0, 1, 2]]))
    defaults = dbscan({})
    assert defaults.method == "surface" and defaults.noise == "attach" and defaults.eps == "auto"
    assert defaults.surface_rings == "auto" and defaults.whole_pieces and not defaults.surface_core
