"""ARKit clips: reading a file, sampling to timesteps (0 = neutral), the own clip and the head turn."""

from __future__ import annotations

import logging

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.arkit_clip import parse_clip
from faceparts_pipeline.lam.clip import clip_weights, head_turn, own_clip_weights, read_clip, turn_pivot
from tests.lam.conftest import CLIP, clip_json, realdata_path

MESH_NAMES = ["eyeBlinkLeft", "eyeBlinkRight", "jawOpen", "mouthSmileLeft", "mouthSmileRight", "browInnerUp"]


def test_missing_clip_file(tmp_path) -> None:
    with pytest.raises(AvatarInputError, match=r"absent\.json: expected a readable ARKit clip"):
        read_clip(tmp_path / "absent.json")


def test_sampling_neutral_first_and_spread_over_the_clip(caplog: pytest.LogCaptureFixture) -> None:
    frames = [[i / 10, 1 - i / 10, 0.5] for i in range(11)]
    clip = parse_clip(clip_json(["jawOpen", "eyeBlinkLeft", "tongueOut"], frames), "c.json")
    with caplog.at_level(logging.INFO):
        weights = clip_weights(clip, MESH_NAMES, timesteps=6)
    assert "tongueOut" in caplog.text  # the mesh lacks it: said, then ignored
    assert weights.shape == (6, len(MESH_NAMES))
    np.testing.assert_array_equal(weights[0], 0)  # neutral
    jaw = weights[:, MESH_NAMES.index("jawOpen")]
    np.testing.assert_allclose(jaw[1:], [0.0, 0.2, 0.5, 0.8, 1.0], atol=1e-6)  # frames 0, 2, 5, 8, 10 of 11
    np.testing.assert_allclose(weights[1:, MESH_NAMES.index("eyeBlinkLeft")], 1 - jaw[1:], atol=1e-6)
    np.testing.assert_array_equal(weights[:, MESH_NAMES.index("browInnerUp")], 0)  # not in the clip
    assert clip_weights(clip, MESH_NAMES, timesteps=1).shape == (1, len(MESH_NAMES))


def test_weights_outside_unit_range_are_clipped() -> None:
    clip = parse_clip(clip_json(["jawOpen"], [[1.2], [-0.1]]), "c.json")
    np.testing.assert_array_equal(clip.weights[:, 0], [1.0, 0.0])


def test_clip_without_any_mesh_target_is_refused() -> None:
    clip = parse_clip(clip_json(["tongueOut"], [[0.5]]), "only_tongue.json")
    with pytest.raises(AvatarInputError, match=r"only_tongue\.json, field 'names': expected some of the mesh's morph targets"):
        clip_weights(clip, MESH_NAMES, 5)


@pytest.mark.parametrize("bad", [0, -3, 2.5, "20", True])
def test_bad_timesteps(bad) -> None:
    with pytest.raises(AvatarInputError, match="lam_timesteps"):
        own_clip_weights(MESH_NAMES, bad)


def test_own_clip_has_blinks_jaw_smile_and_brows() -> None:
    weights = own_clip_weights(MESH_NAMES, 20)
    assert weights.shape == (20, len(MESH_NAMES))
    np.testing.assert_array_equal(weights[0], 0)
    peaks = dict(zip(MESH_NAMES, weights.max(axis=0), strict=True))
    assert all(peaks[n] > 0.5 for n in MESH_NAMES), peaks
    blink = weights[:, 0]
    assert ((blink[1:] > 0.5) & (blink[:-1] <= 0.5)).sum() >= 2  # at least two blinks
    assert (weights.max(axis=1)[1:] > 0.05).mean() > 0.7  # most timesteps show an expression
    assert np.all((weights >= 0) & (weights <= 1))


def test_head_turn_gentle_smooth_and_neutral_first() -> None:
    turn = head_turn(20)
    np.testing.assert_array_equal(turn[0], np.eye(3))
    angles = Rotation.from_matrix(turn).as_euler("YXZ", degrees=True)
    assert 14.0 < np.abs(angles[:, 0]).max() <= 15.0 + 1e-9 and angles[:, 0].min() < -14  # both ways
    assert 0 < np.abs(angles[:, 1]).max() <= 5.0 + 1e-9
    np.testing.assert_allclose(angles[:, 2], 0, atol=1e-6)
    steps = (Rotation.from_matrix(turn[1:]) * Rotation.from_matrix(turn[:-1]).inv()).magnitude()
    assert np.degrees(steps).max() < 6  # no jumps between timesteps
    np.testing.assert_allclose(np.linalg.det(turn), 1)


def test_turn_pivot_near_the_neck() -> None:
    points = np.array([[-0.1, 1.5, -0.1], [0.1, 1.8, 0.1]])
    np.testing.assert_allclose(turn_pivot(points), [0.0, 1.59, 0.0])


def test_real_clip() -> None:
    clip = read_clip(realdata_path(CLIP))
    assert len(clip.names) == 52 and clip.weights.shape == (973, 52) and "tongueOut" in clip.names
    assert 0.9 < clip.weights.max() <= 1.0
