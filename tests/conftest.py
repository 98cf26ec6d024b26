"""Shared fixtures: random Gaussian tables and one tiny demo avatar; the order the test files run in."""

from __future__ import annotations

from collections import Counter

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


# One test that runs for minutes on its own (the Dask cases, in a fresh process with a cluster of their own, ~7 min):
# scheduled by xdist's order (the files with the most tests first) it came last and ran alone at the end, while the
# other process sat idle. It goes first; the other files follow with the most tests first (`make test` runs with
# ``--no-loadscope-reorder``, so xdist keeps this order).
RUN_FIRST = ("tests/runners/test_dask_runner.py",)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Run the long lone files first, then the files with the most tests (xdist's own order otherwise)."""
    files = [item.nodeid.split("::")[0] for item in items]
    count, first = Counter(files), {}
    for i, f in enumerate(files):
        first.setdefault(f, i)
    order = sorted(range(len(items)), key=lambda i: (files[i] not in RUN_FIRST, -count[files[i]], first[files[i]], i))
    items[:] = [items[i] for i in order]
