"""Trained disentanglers as plain checkpoint dicts, and relabelling avatars with them."""

from __future__ import annotations

from typing import Any

import numpy as np

from faceparts_pipeline.segment.model import Disentangler, DisentanglerConfig, PointInputs
from faceparts_pipeline.segment.train import TrainingConfig, TrainingResult


def to_checkpoint(result: TrainingResult, training: TrainingConfig, avatar: str) -> dict[str, Any]:
    """State dict + everything needed to rebuild and judge the model."""
    return {
        "avatar": avatar,
        "model_config": result.model.config.as_dict(),
        "training_config": training.as_dict(),
        "state_dict": result.model.state_dict(),
        "loss_history": list(result.loss_history),
        "channel_usage": result.channel_usage.tolist(),
    }


def from_checkpoint(checkpoint: dict[str, Any]) -> Disentangler:
    """Rebuild a trained disentangler (e.g. to relabel an avatar)."""
    model = Disentangler(DisentanglerConfig.from_dict(checkpoint["model_config"]))
    model.load_state_dict(checkpoint["state_dict"])
    model.eval()
    return model


def relabel(checkpoint: dict[str, Any], xyz: np.ndarray) -> np.ndarray:
    """Channels of normalised centres under a saved model."""
    model = from_checkpoint(checkpoint)
    return model.label(PointInputs.build(xyz, model.config))
