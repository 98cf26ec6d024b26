"""The precomputed hash grid against a direct, slow evaluation of the Instant-NGP encoding."""

from __future__ import annotations

import numpy as np
import torch

from faceparts_pipeline.segment.hashgrid import PRIMES, HashGridConfig, HashGridEncoding, _torch_encode, hash_lookup

CONFIG = HashGridConfig(num_levels=4, features_per_level=2, log2_table_size=10, min_res=4, max_res=64)


def _slow_encode(point: np.ndarray, table: np.ndarray, config: HashGridConfig) -> np.ndarray:
    """One point, straight from the definition: hash the 8 corners, trilinear blend, per level."""
    out = []
    for level, scale in enumerate(config.resolutions()):
        p = point * scale
        base = np.floor(p).astype(np.int64)
        frac = p - base
        value = np.zeros(config.features_per_level)
        for dx in (0, 1):
            for dy in (0, 1):
                for dz in (0, 1):
                    corner = base + np.array([dx, dy, dz])
                    h = (int(corner[0]) * PRIMES[0]) ^ (int(corner[1]) * PRIMES[1]) ^ (int(corner[2]) * PRIMES[2])
                    row = h % config.table_size + level * config.table_size
                    w = (frac[0] if dx else 1 - frac[0]) * (frac[1] if dy else 1 - frac[1]) * (frac[2] if dz else 1 - frac[2])
                    value += w * table[row]
        out.append(value)
    return np.concatenate(out)


def test_resolutions_are_geometric_from_min_to_max():
    res = HashGridConfig().resolutions()
    assert res[0] == 16 and abs(res[-1] - 2048) <= 1 and (np.diff(res) > 0).all()  # float32 pow, as nerfstudio
    assert HashGridConfig().output_dim == 32


def test_encoding_matches_direct_evaluation():
    rng = np.random.default_rng(0)
    points = rng.random((50, 3))
    encoder = HashGridEncoding(CONFIG, init_scale=1.0, seed=3)
    lookup = hash_lookup(points, CONFIG)
    ours = encoder(lookup, torch.arange(50)).detach().numpy()
    table = encoder.table.detach().numpy().astype(np.float64)
    slow = np.stack([_slow_encode(p, table, CONFIG) for p in points])
    np.testing.assert_allclose(ours, slow, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(lookup.weight.sum(axis=2), 1.0, atol=1e-6)  # trilinear weights sum to one


def test_backward_is_the_scatter_of_the_forward():
    rng = np.random.default_rng(1)
    lookup = hash_lookup(rng.random((200, 3)), CONFIG)
    encoder = HashGridEncoding(CONFIG, init_scale=1.0)
    ids = torch.tensor(rng.choice(200, 64, replace=False))
    grad_out = torch.randn(64, CONFIG.output_dim, dtype=torch.float32)
    encoder(lookup, ids).backward(grad_out)
    table = encoder.table.detach().clone().requires_grad_(True)
    _torch_encode(table, lookup, ids).backward(grad_out)  # autograd of plain torch ops as reference
    np.testing.assert_allclose(encoder.table.grad.numpy(), table.grad.numpy(), rtol=1e-5, atol=1e-6)
