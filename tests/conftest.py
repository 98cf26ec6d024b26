"""Shared fixtures: random Gaussian tables and one tiny demo avatar."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo.avatars import DemoAvatar, synthesize_avatar


def random_table(n: int = 50, sh_degree: int = 3, binding_faces: int | None = 10, seed: int = 0) -> pd.DataFrame:
    """A valid Gaussian table of random values (float32 everywhere, int32 binding)."""
    rng = np.random.default_rng(seed)
    columns = {name: rng.normal(size=n).astype(np.float32) for name in gt.float_columns(sh_degree)}
    quats = np.stack([columns[c] for c in gt.ROTATION], axis=1).astype(np.float64)
    for i, name in enumerate(gt.ROTATION):  # unit rotations, as the PLY reader returns them
        columns[name] = (quats[:, i] / np.linalg.norm(quats, axis=1)).astype(np.float32)
    if binding_faces is not None:
        columns[gt.BINDING] = rng.integers(0, binding_faces, n)
    return gt.make_table(columns, avatar_id="random", sh_degree=sh_degree)


@pytest.fixture(scope="session")
def tiny_avatar() -> DemoAvatar:
    """A demo avatar small enough for unit tests (3k Gaussians, 4 timesteps)."""
    return synthesize_avatar("tiny_00", 0, num_gaussians=3000, num_timesteps=4, seed=3)
