"""Multi-resolution hash-grid encoding (Instant-NGP / nerfstudio) for points that never move.

The Gaussian centres are fixed while the disentangler trains, so each point's 8 hashed corner
indices and trilinear weights per level are computed once (:func:`hash_lookup`). A training step is
then a weighted gather (forward) and a scatter-add into the tables (backward). Both kernels are
hand-written in numba because torch's own gather/scatter (``index_add_``, ``embedding_bag``) are
10-15x slower here (shared/research/performance.md); the backward runs one level per thread, and
every level owns its slice of the table, so the scatter needs no atomics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import torch

from faceparts_pipeline.parameters import setting

PRIMES = (1, 2654435761, 805459861)  # nerfstudio / Instant-NGP spatial hash
_CORNERS = np.array([[(c >> 0) & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)], dtype=np.int64)


@dataclass(frozen=True)
class HashGridConfig:
    """L levels of F features in tables of 2^log2_table_size, resolutions min_res -> max_res (geometric)."""

    num_levels: int = setting(16, ge=1)
    features_per_level: int = setting(2, ge=1)
    log2_table_size: int = setting(19, ge=1)
    min_res: int = setting(16, ge=1)
    max_res: int = setting(2048, ge=1)

    @property
    def table_size(self) -> int:
        return 2**self.log2_table_size

    @property
    def output_dim(self) -> int:
        return self.num_levels * self.features_per_level

    def resolutions(self) -> np.ndarray:
        """Per-level grid scalings, ``floor(min_res * growth^l)`` as nerfstudio computes them."""
        if self.num_levels == 1:
            return np.array([float(self.min_res)])
        growth = np.exp((np.log(self.max_res) - np.log(self.min_res)) / (self.num_levels - 1))
        # computed in float32 exactly as nerfstudio does, so both give the same grid at every level
        return torch.floor(self.min_res * growth ** torch.arange(self.num_levels)).numpy().astype(np.float64)


@dataclass(frozen=True)
class HashLookup:
    """Precomputed corners of every point at every level, level-major: ``(L, N, 8)``.

    ``index`` holds rows of the flattened ``(L * T, F)`` table; ``weight`` the trilinear weights.
    Level-major storage lets a kernel sweep one level's 2^19-row slice at a time (it stays in cache).
    """

    index: np.ndarray  # int32 (L, N, 8)
    weight: np.ndarray  # float32 (L, N, 8)

    @property
    def num_points(self) -> int:
        return int(self.index.shape[1])


def hash_lookup(points: np.ndarray, config: HashGridConfig) -> HashLookup:
    """Corner rows and trilinear weights of points in ``[0, 1]^3`` (computed once per avatar)."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"hash_lookup: expected points of shape (N, 3), found {points.shape}")
    if config.num_levels * config.table_size >= 2**31:
        raise ValueError("hash grid too large: num_levels * 2^log2_table_size must stay below 2^31")
    n, levels, size = len(points), config.num_levels, config.table_size
    index = np.empty((levels, n, 8), dtype=np.int32)
    weight = np.empty((levels, n, 8), dtype=np.float32)
    primes = np.array(PRIMES, dtype=np.uint64)
    for level, scale in enumerate(config.resolutions()):
        scaled = points * scale
        base = np.floor(scaled)
        frac = scaled - base
        corners = base.astype(np.int64)[:, None, :] + _CORNERS[None]  # (N, 8, 3)
        hashed = corners.astype(np.uint64) * primes
        h = np.bitwise_xor(np.bitwise_xor(hashed[..., 0], hashed[..., 1]), hashed[..., 2]) % np.uint64(size)
        index[level] = h.astype(np.int64) + level * size
        w = np.where(_CORNERS[None].astype(bool), frac[:, None, :], 1.0 - frac[:, None, :])
        weight[level] = w.prod(axis=2)
    return HashLookup(index, weight)


@numba.njit(parallel=True, cache=True, fastmath=True)
def _forward(index, weight, ids, table, out):
    levels = index.shape[0]
    features = table.shape[1]
    for level in range(levels):  # one level's table slice at a time, points in parallel
        for p in numba.prange(ids.shape[0]):
            q = ids[p]
            for f in range(features):
                acc = numba.float32(0.0)
                for c in range(8):
                    acc += weight[level, q, c] * table[index[level, q, c], f]
                out[p, level * features + f] = acc


@numba.njit(parallel=True, cache=True, fastmath=True)
def _backward(index, weight, ids, grad_out, grad_table, order):
    # grad_out is level-major (L, B, F) here, so each thread streams its level's gradients
    levels = index.shape[0]
    features = grad_table.shape[1]
    for i in numba.prange(levels):  # each level writes only its own rows: no races
        level = order[i]
        for p in range(ids.shape[0]):
            q = ids[p]
            for c in range(8):
                row = index[level, q, c]
                w = weight[level, q, c]
                for f in range(features):
                    grad_table[row, f] += w * grad_out[level, p, f]


@numba.njit(parallel=True, cache=True)
def _to_level_major(grad_out, out):
    # (B, L*F) -> (L, B, F), parallel over points (torch's strided copy_ takes twice as long)
    levels, features = out.shape[0], out.shape[2]
    for p in numba.prange(grad_out.shape[0]):
        for level in range(levels):
            for f in range(features):
                out[level, p, f] = grad_out[p, level * features + f]


class _Encode(torch.autograd.Function):
    """Forward gathers; backward scatter-adds straight into ``table.grad``.

    Accumulating in place (instead of returning a fresh 67 MB gradient for autograd to copy) is
    what keeps a step cheap; it has the usual semantics: gradients add up until ``zero_grad``.
    """

    @staticmethod
    def forward(ctx, table: torch.Tensor, lookup: HashLookup, ids: torch.Tensor) -> torch.Tensor:
        ctx.lookup, ctx.ids, ctx.table = lookup, ids, table
        out = torch.empty((ids.shape[0], lookup.index.shape[0] * table.shape[1]), dtype=torch.float32)
        _forward(lookup.index, lookup.weight, ids.numpy(), table.detach().contiguous().numpy(), out.numpy())
        return out

    @staticmethod
    def backward(ctx, grad_out: torch.Tensor):
        table = ctx.table
        if table.grad is None:
            table.grad = torch.zeros_like(table)
        levels, features = ctx.lookup.index.shape[0], table.shape[1]
        level_major = _scratch(table, (levels, grad_out.shape[0], features))
        _to_level_major(grad_out.contiguous().numpy(), level_major.numpy())
        order = _balanced_levels(levels, numba.get_num_threads())
        _backward(ctx.lookup.index, ctx.lookup.weight, ctx.ids.numpy(), level_major.numpy(), table.grad.numpy(), order)
        return None, None, None


def _balanced_levels(levels: int, threads: int) -> np.ndarray:
    """Level order for the backward's prange: numba hands each thread a contiguous run of it, and fine
    levels (cache-missing scatters) cost about twice the coarse ones, so each run takes every
    ``threads``-th level instead of all the coarse or all the fine ones (measured: 30 -> 22 ms)."""
    return np.concatenate([np.arange(t, levels, threads) for t in range(threads)]).astype(np.int64)


_SCRATCH: dict[tuple, torch.Tensor] = {}


def _scratch(table: torch.Tensor, shape: tuple[int, ...]) -> torch.Tensor:
    """A reused buffer for the level-major gradient: a fresh 10+ MB tensor per step costs more in page
    faults than the copy into it. Backward passes run one at a time, so one buffer per shape suffices."""
    key = (id(table), shape)
    if key not in _SCRATCH:
        _SCRATCH.clear()  # keep only the current shape (batch sizes change at the end of an epoch)
        _SCRATCH[key] = torch.empty(shape, dtype=torch.float32)
    return _SCRATCH[key]


def _torch_encode(table: torch.Tensor, lookup: HashLookup, ids: torch.Tensor) -> torch.Tensor:
    """The same encoding with torch ops (for CUDA, where the numba kernels do not run)."""
    index = torch.from_numpy(lookup.index).to(table.device)[:, ids.to(table.device)].long()  # (L, B, 8)
    weight = torch.from_numpy(lookup.weight).to(table.device)[:, ids.to(table.device)]
    out = (table[index] * weight.unsqueeze(-1)).sum(dim=2)  # (L, B, F)
    return out.permute(1, 0, 2).reshape(ids.shape[0], -1)


class HashGridEncoding(torch.nn.Module):
    """Trainable hash tables; ``forward(lookup, ids)`` encodes the precomputed points ``ids``."""

    def __init__(self, config: HashGridConfig, init_scale: float = 1e-4, seed: int = 0) -> None:
        super().__init__()
        self.config = config
        generator = torch.Generator().manual_seed(seed)
        table = (
            torch.rand((config.num_levels * config.table_size, config.features_per_level), generator=generator) * 2 - 1
        ) * init_scale
        self.table = torch.nn.Parameter(table)

    @property
    def output_dim(self) -> int:
        return self.config.output_dim

    def forward(self, lookup: HashLookup, ids: torch.Tensor) -> torch.Tensor:
        if len(ids) and (int(ids.min()) < 0 or int(ids.max()) >= lookup.num_points):
            raise IndexError(f"point ids must lie in 0..{lookup.num_points - 1}")  # the kernels do not bounds-check
        if self.table.device.type == "cpu":
            return _Encode.apply(self.table, lookup, ids.to(torch.int64))
        return _torch_encode(self.table, lookup, ids)
