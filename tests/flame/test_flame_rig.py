"""FLAME: LBS against a direct computation, teeth, the rig dataset posing flame_param.npz (the files: tests/formats/)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from kedro.io import DatasetError
from scipy.spatial.transform import Rotation

from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.flame.lbs import blend_shapes, skin
from faceparts_pipeline.flame.teeth import add_teeth, teeth_faces
from faceparts_pipeline.formats.flame_model import load_flame_model
from faceparts_pipeline.formats.gaussian_ply import write_gaussian_ply
from tests.flame.synthetic import flame_like_model, model_from_rig, small_model_file, write_flame_params, write_model


@pytest.fixture
def small_model(tmp_path):
    return small_model_file(tmp_path)


def _direct_lbs(model, shaped: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """One timestep the slow way: correctives, then each joint's rigid motion chained through its parents."""
    rots = [Rotation.from_rotvec(p) for p in pose]
    feature = np.concatenate([(r.as_matrix() - np.eye(3)).ravel() for r in rots[1:]])
    posed = shaped + model.posedirs @ feature
    joints = model.j_regressor @ shaped

    def move(j: int, x: np.ndarray) -> np.ndarray:  # joint j's motion: rotate about it, then its parent's
        y = rots[j].apply(x - joints[j]) + joints[j]
        parent = model.parents[j]
        return y if parent < 0 else move(parent, y)

    return np.stack([sum(model.weights[v, j] * move(j, posed[v]) for j in range(len(rots))) for v in range(len(posed))])


def test_lbs_matches_a_direct_computation(small_model):
    model = load_flame_model(small_model.read_bytes(), small_model)
    rng = np.random.default_rng(3)
    shape, expr = rng.normal(size=10), rng.normal(size=(2, 100))
    pose = rng.normal(0, 0.4, (2, 5, 3))
    shaped = blend_shapes(model, shape, expr)
    expected0 = model.v_template + model.shapedirs[:, :, :10] @ shape + model.shapedirs[:, :, 10:] @ expr[0]
    np.testing.assert_allclose(shaped[0], expected0, atol=1e-12)
    posed = skin(model, shaped, pose)
    for t in range(2):
        np.testing.assert_allclose(posed[t], _direct_lbs(model, shaped[t], pose[t]), atol=1e-10)
    np.testing.assert_allclose(skin(model, shaped, np.zeros_like(pose)), shaped, atol=1e-12)  # rest pose: no motion


def test_teeth_follow_gaussianavatars_counts_order_and_skinning(tmp_path):
    rng = np.random.default_rng(1)
    template = rng.normal(0, 0.1, (5023, 3))  # FLAME's vertex count, so the lip rings exist
    path = write_model(
        flame_like_model(template, rng.integers(0, 5023, (9976, 3)), np.arange(10), num_shape=2), tmp_path / "m.pkl"
    )
    model = add_teeth(load_flame_model(path.read_bytes(), path))
    assert model.num_vertices == 5143 and len(model.faces) == 10144 and model.teeth
    # spot checks against GaussianAvatars' hand-written face table (flame_model/flame.py, add_teeth)
    f = teeth_faces()
    assert f[0].tolist() == [0, 31, 30] and f[14].tolist() == [7, 8, 37] and f[15].tolist() == [8, 38, 37]
    assert f[28].tolist() == [60, 75, 76] and f[56].tolist() == [75, 30, 76] and f[84].tolist() == [45, 46, 15]
    assert f[112].tolist() == [90, 106, 105] and f[167].tolist() == [118, 119, 59]
    assert len({tuple(sorted(face)) for face in f}) == 168 and set(f.ravel()) == set(range(120))
    jaw = np.zeros((1, 5, 3))
    jaw[0, 2] = [0.4, 0, 0]  # open the jaw: lower teeth move, upper teeth (on the neck joint) do not
    shaped = blend_shapes(model, np.zeros(2), np.zeros((1, 100)))
    moved = np.linalg.norm(skin(model, shaped, jaw)[0] - shaped[0], axis=1)
    upper, lower = np.r_[5023:5038, 5053:5068, 5083:5113], np.r_[5038:5053, 5068:5083, 5113:5143]
    assert moved[upper].max() < 1e-12 < moved[lower].min()


def test_rig_dataset_poses_flame_params_with_the_users_model(tmp_path, tiny_avatar):
    model_path = write_model(model_from_rig(tiny_avatar.rig), tmp_path / "generic_model.pkl")
    masks_path = tmp_path / "FLAME_masks.pkl"
    masks_path.write_bytes(pickle.dumps({"lips": np.unique(tiny_avatar.rig.faces[tiny_avatar.rig.regions["lips"]])}))
    folder = tmp_path / "avatars" / "ga_00"
    folder.mkdir(parents=True)
    (folder / "point_cloud.ply").write_bytes(write_gaussian_ply(tiny_avatar.gaussians))
    write_flame_params(folder / "flame_param.npz", tiny_avatar.rig.num_vertices)
    dataset = RigDataset(filepath=str(folder / "rig.npz"), flame_model=str(model_path), flame_masks=str(masks_path))
    rig = dataset.load()
    assert rig.num_timesteps == 4 and rig.num_faces == tiny_avatar.rig.num_faces and rig.neutral_timestep == 0
    assert set(rig.regions["lips"]) >= set(tiny_avatar.rig.regions["lips"])  # faces with all vertices in the mask
    turned = rig.vertices_at(3) - rig.vertices_at(0)
    assert np.abs(turned).max() > 0.01  # the head turns and the jaw opens over the sequence
    with pytest.raises(DatasetError, match="conf/local/globals.yml"):
        RigDataset(filepath=str(folder / "rig.npz")).load()


def test_plain_3dgs_needs_no_rig_and_a_rigged_one_without_rig_is_an_error(tmp_path, tiny_avatar):
    folder = tmp_path / "plain"
    folder.mkdir()
    plain = tiny_avatar.gaussians.drop(columns="binding")
    (folder / "point_cloud.ply").write_bytes(write_gaussian_ply(plain))
    assert RigDataset(filepath=str(folder / "rig.npz")).load() is None
    assert "binding" not in AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).load().columns
    (folder / "point_cloud.ply").write_bytes(write_gaussian_ply(tiny_avatar.gaussians))
    with pytest.raises(DatasetError, match="flame_param.npz"):
        RigDataset(filepath=str(folder / "rig.npz")).load()
