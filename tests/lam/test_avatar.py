"""``read_lam``: LAM Gaussians bound to the head mesh, triangle-local, and a rig driven by an ARKit clip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from faceparts_pipeline.lam.avatar import load_lam
from faceparts_pipeline.rig import Rig
from tests.lam.conftest import CLIP, HEADS, TinyLam, realdata_path

TOLERANCE_M = 1e-5


def _check_round_trip(table: pd.DataFrame, rig: Rig, world: np.ndarray, rgb, opacity, log_scale, quats) -> None:
    """globalize at the neutral timestep gives back LAM's own Gaussians."""
    assert table.attrs["frame"] == "local" and gt.BINDING in table.columns
    back = globalize(table, rig, 0)
    error = np.abs(back[gt.POSITION].to_numpy(np.float64) - world).max()
    assert error < TOLERANCE_M, error
    np.testing.assert_allclose(back[gt.SCALE].to_numpy(), log_scale, atol=1e-5)
    np.testing.assert_array_equal(back[gt.OPACITY].to_numpy(), opacity)
    np.testing.assert_allclose(gt.rgb_from_dc(back[gt.F_DC].to_numpy()), rgb, atol=1e-6)
    relative = Rotation.from_quat(back[gt.ROTATION].to_numpy(np.float64), scalar_first=True).inv() * Rotation.from_quat(
        np.asarray(quats, np.float64), scalar_first=True
    )
    assert np.degrees(relative.magnitude()).max() < 0.01


def test_tiny_round_trip_and_rig(tiny_zip: Path, tiny: TinyLam) -> None:
    table, rig = read_lam(tiny_zip, timesteps=7)
    assert rig.num_timesteps == 7 and rig.neutral_timestep == 0 and rig.regions == {}
    np.testing.assert_array_equal(rig.faces, tiny.faces)
    np.testing.assert_array_equal(rig.vertices[0], tiny.positions)  # neutral: no weights, no turn
    _check_round_trip(
        table, rig, tiny.positions.astype(np.float64) + tiny.offsets, tiny.rgb, tiny.opacity, tiny.scales, tiny.quats
    )
    binding = table[gt.BINDING].to_numpy()
    assert all(i in tiny.faces[f] for i, f in enumerate(binding))  # each Gaussian on a triangle of its own vertex
    assert table.attrs["avatar_id"] == "tiny" and table.attrs["source_file"] == str(tiny_zip) and table.attrs["sh_degree"] == 0
    assert len(table.attrs["source_sha256"]) == 64
    assert all(np.abs(rig.vertices[t] - rig.vertices[0]).max() > 1e-3 for t in range(1, 6))  # it moves


def test_clip_object_and_avatar_id(tiny_zip: Path, tmp_path: Path) -> None:
    clip = tmp_path / "clip.json"
    clip.write_text('{"names": ["jawOpen", "tongueOut"], "frames": [{"weights": [1.0, 1.0]}]}')
    table, rig = read_lam(tiny_zip, clip=clip, timesteps=2, avatar_id="me")
    assert table.attrs["avatar_id"] == "me"
    moved = np.abs(rig.vertices[1] - rig.vertices[0]).max(axis=1)
    assert moved.max() > 0.005  # the jaw drops a centimetre (and the head turns a little)


@pytest.fixture(scope="module", params=sorted(HEADS))
def real_head(request: pytest.FixtureRequest) -> tuple[str, pd.DataFrame, Rig]:
    path = realdata_path(HEADS[request.param])
    table, rig = read_lam(path, clip=realdata_path(CLIP))
    return request.param, table, rig


def test_real_head_counts_and_round_trip(real_head) -> None:
    head, table, rig = real_head
    assert len(table) == 20018 and rig.num_faces == 39904 and rig.num_vertices == 20018 and rig.num_timesteps == 20
    lam = load_lam(realdata_path(HEADS[head]))  # the parsed archive: LAM's own world-space Gaussians
    g = lam.gaussians
    rgb = gt.rgb_from_dc(g[gt.F_DC].to_numpy())
    assert rgb.min() >= 0 and rgb.max() <= 1  # LAM's f_dc_* were RGB
    _check_round_trip(
        table,
        rig,
        g[gt.POSITION].to_numpy(np.float64),
        rgb,
        g[gt.OPACITY].to_numpy(),
        g[gt.SCALE].to_numpy(),
        g[gt.ROTATION].to_numpy(),
    )
    binding = table[gt.BINDING].to_numpy()
    assert (rig.faces[binding] == np.arange(20018)[:, None]).any(axis=1).all()  # bound to a triangle of its vertex
    # world position of Gaussian i = skin.glb vertex i + offset row i: a sharp surface, median neighbour ~1-2 mm
    world = g[gt.POSITION].to_numpy()
    distance, _ = cKDTree(world).query(world, k=2)
    assert np.median(distance[:, 1]) < 0.0025


def test_real_rig_neutral_and_motion(real_head) -> None:
    head, table, rig = real_head
    lam = load_lam(realdata_path(HEADS[head]))
    np.testing.assert_array_equal(rig.vertices[0], lam.mesh.positions)  # neutral = zero weights, no turn
    motion = np.abs(rig.vertices[1:] - rig.vertices[0]).max(axis=(1, 2))
    assert (motion > 0.002).all() and motion.max() < 0.1  # every timestep moves; the turn is gentle
    assert np.isfinite(globalize(table, rig, rig.num_timesteps - 1)[gt.POSITION].to_numpy()).all()


def test_real_reads_are_deterministic_and_share_topology() -> None:
    a, rig_a = read_lam(realdata_path(HEADS["nyx"]), timesteps=3)
    b, rig_b = read_lam(realdata_path(HEADS["p2-1"]), timesteps=3)
    again, _ = read_lam(realdata_path(HEADS["nyx"]), timesteps=3)
    assert a.equals(again)
    np.testing.assert_array_equal(rig_a.faces, rig_b.faces)  # one topology: parts transfer between the two
    assert rig_a.num_timesteps == 3
