"""Training stops once the loss has settled, deterministically: the same seed gives the same epochs and labels."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.segment.features import gaussian_features, normalized_positions
from faceparts_pipeline.segment.hashgrid import HashGridConfig
from faceparts_pipeline.segment.model import DisentanglerConfig, PointInputs
from faceparts_pipeline.segment.train import TrainingConfig, train_disentangler

SMALL = DisentanglerConfig(k=3, hidden=32, hash_grid=HashGridConfig(num_levels=4, log2_table_size=12, min_res=8, max_res=64))


def test_settled_means_no_recent_hard_phase_epoch_beat_the_earlier_best_by_min_delta():
    config = TrainingConfig(epochs=8, hard_from=0.25, stop_patience=3, stop_min_delta=0.01, min_epochs=5)
    assert config.hard_start() == 2
    falling = [1.0, 0.8, 0.6, 0.5, 0.4, 0.3]
    assert not config.settled(falling)
    flat = [1.0, 0.8, 0.6, 0.5, 0.5, 0.499, 0.4999]  # the last 3 beat the hard phase's 0.5 by < 1%
    assert config.settled(flat)
    assert not config.settled(flat[:4])  # fewer than min_epochs
    assert not TrainingConfig(stop_patience=0, min_epochs=1).settled(flat)  # 0: never stops early
    soft_plateau = [1.0, 0.5] + [0.4] * 13  # flat, but all before the hard phase (epoch 20 of 40): not judged
    assert not TrainingConfig(epochs=40, stop_patience=3, min_epochs=5).settled(soft_plateau)
    with pytest.raises(ValueError, match="stop_patience"):
        train_disentangler(np.zeros((4, 3)), np.zeros((4, 56)), SMALL, TrainingConfig(stop_patience=-1))


def test_training_stops_when_the_loss_settles_and_seeds_repeat_it(tiny_avatar):
    world = globalize(tiny_avatar.gaussians, tiny_avatar.rig, tiny_avatar.rig.neutral_timestep)
    xyz, targets = normalized_positions(world), gaussian_features(world)
    config = TrainingConfig(epochs=30, batch_size=1024, hard_from=0.2, min_epochs=3, stop_patience=2, stop_min_delta=0.05)
    runs = [train_disentangler(xyz, targets, SMALL, config, progress=False) for _ in range(2)]
    first, second = runs
    assert first.stopped_early and config.hard_start() + 3 <= len(first.loss_history) < 30
    assert config.settled(first.loss_history) and not config.settled(first.loss_history[:-1])
    assert first.loss_history == second.loss_history
    inputs = PointInputs.build(xyz, SMALL)
    np.testing.assert_array_equal(first.model.label(inputs), second.model.label(inputs))


def test_two_trainings_at_once_in_one_process_give_what_each_gives_alone(tiny_avatar):
    """A Dask worker with two threads trains two avatars at once: each model draws only from its own generator."""
    world = globalize(tiny_avatar.gaussians, tiny_avatar.rig, tiny_avatar.rig.neutral_timestep)
    xyz, targets = normalized_positions(world), gaussian_features(world)
    configs = [TrainingConfig(epochs=6, batch_size=512, seed=seed, stop_patience=0) for seed in (1, 2)]
    alone = [train_disentangler(xyz, targets, SMALL, config, progress=False) for config in configs]
    with ThreadPoolExecutor(2) as pool:
        together = list(pool.map(lambda c: train_disentangler(xyz, targets, SMALL, c, progress=False), configs))
    inputs = PointInputs.build(xyz, SMALL)
    for one, other in zip(alone, together, strict=True):
        assert one.loss_history == other.loss_history
        np.testing.assert_array_equal(one.model.label(inputs), other.model.label(inputs))
