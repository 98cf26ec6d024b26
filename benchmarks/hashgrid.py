"""Hash-grid encoding: ours (precomputed lookups + numba) against nerfstudio's torch algorithm.

One process, the same 100k points (a demo avatar's Gaussian centres, normalised as the segment
pipeline does), L=16, F=2, table 2^19, resolutions 16..2048, the same table values for both.
The baseline is a faithful re-implementation of nerfstudio's
``HashEncoding(implementation="torch").pytorch_fwd`` (nerfstudio/field_components/encodings.py):
per call it scales, floors/ceils, hashes the 8 corners and lerps, all in torch, with autograd
doing the backward. Ours computes corners and weights once per avatar (timed separately, it is
not part of a training step). Forward+backward is the encoding's forward, then its backward of a
fixed upstream gradient (what the MLP sends back in training); the same step with a toy
``square().sum()`` loss, whose ~10 ms cost both sides pay alike, is printed too. Also times one
training epoch of the default disentangler.
Last line: ``speedup: <forward+backward ratio>``.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import torch

from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.segment.features import gaussian_features, normalized_positions
from faceparts_pipeline.segment.hashgrid import HashGridConfig, HashGridEncoding, hash_lookup
from faceparts_pipeline.segment.model import DisentanglerConfig
from faceparts_pipeline.segment.train import TrainingConfig, train_disentangler

RUNS = 7


class NerfstudioTorchHashEncoding(torch.nn.Module):
    """nerfstudio's ``HashEncoding`` with ``implementation="torch"``, algorithm unchanged."""

    def __init__(self, config: HashGridConfig, table: torch.Tensor) -> None:
        super().__init__()
        self.num_levels = config.num_levels
        self.hash_table_size = config.table_size
        levels = torch.arange(config.num_levels)
        growth = np.exp((np.log(config.max_res) - np.log(config.min_res)) / (config.num_levels - 1))
        self.scalings = torch.floor(config.min_res * growth**levels)
        self.hash_offset = levels * self.hash_table_size
        self.hash_table = torch.nn.Parameter(table.clone())

    def hash_fn(self, in_tensor: torch.Tensor) -> torch.Tensor:
        in_tensor = in_tensor * torch.tensor([1, 2654435761, 805459861])
        x = torch.bitwise_xor(in_tensor[..., 0], in_tensor[..., 1])
        x = torch.bitwise_xor(x, in_tensor[..., 2])
        x %= self.hash_table_size
        x += self.hash_offset
        return x

    def forward(self, in_tensor: torch.Tensor) -> torch.Tensor:
        in_tensor = in_tensor[..., None, :]
        scaled = in_tensor * self.scalings.view(-1, 1)
        scaled_c = torch.ceil(scaled).type(torch.int32)
        scaled_f = torch.floor(scaled).type(torch.int32)
        offset = scaled - scaled_f
        c, f = scaled_c, scaled_f
        hashed_0 = self.hash_fn(c)
        hashed_1 = self.hash_fn(torch.cat([c[..., 0:1], f[..., 1:2], c[..., 2:3]], dim=-1))
        hashed_2 = self.hash_fn(torch.cat([f[..., 0:1], f[..., 1:2], c[..., 2:3]], dim=-1))
        hashed_3 = self.hash_fn(torch.cat([f[..., 0:1], c[..., 1:2], c[..., 2:3]], dim=-1))
        hashed_4 = self.hash_fn(torch.cat([c[..., 0:1], c[..., 1:2], f[..., 2:3]], dim=-1))
        hashed_5 = self.hash_fn(torch.cat([c[..., 0:1], f[..., 1:2], f[..., 2:3]], dim=-1))
        hashed_6 = self.hash_fn(f)
        hashed_7 = self.hash_fn(torch.cat([f[..., 0:1], c[..., 1:2], f[..., 2:3]], dim=-1))
        f_0, f_1, f_2, f_3 = (self.hash_table[h] for h in (hashed_0, hashed_1, hashed_2, hashed_3))
        f_4, f_5, f_6, f_7 = (self.hash_table[h] for h in (hashed_4, hashed_5, hashed_6, hashed_7))
        f_03 = f_0 * offset[..., 0:1] + f_3 * (1 - offset[..., 0:1])
        f_12 = f_1 * offset[..., 0:1] + f_2 * (1 - offset[..., 0:1])
        f_56 = f_5 * offset[..., 0:1] + f_6 * (1 - offset[..., 0:1])
        f_47 = f_4 * offset[..., 0:1] + f_7 * (1 - offset[..., 0:1])
        f0312 = f_03 * offset[..., 1:2] + f_12 * (1 - offset[..., 1:2])
        f4756 = f_47 * offset[..., 1:2] + f_56 * (1 - offset[..., 1:2])
        encoded_value = f0312 * offset[..., 2:3] + f4756 * (1 - offset[..., 2:3])
        return torch.flatten(encoded_value, start_dim=-2, end_dim=-1)


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def _compare(theirs, ours) -> tuple[float, float, float]:
    """Median times of both and the median of per-round ratios; the two run alternately, so a burst of
    noise on this shared 2-core machine lands on one round of both rather than on one side."""
    theirs(), ours()  # warm-up (numba compiles once; cached on disk)
    rounds = [(_timed(theirs), _timed(ours)) for _ in range(RUNS)]
    return (
        statistics.median(t for t, _ in rounds),
        statistics.median(o for _, o in rounds),
        statistics.median(t / o for t, o in rounds),
    )


def main() -> None:
    n = 100_000
    avatar = synthesize_avatar("bench", 0, num_gaussians=n, num_timesteps=1, seed=0)
    world = globalize(avatar.gaussians, avatar.rig, 0)
    points = normalized_positions(world)
    n = len(points)
    config = HashGridConfig()
    ours = HashGridEncoding(config)
    theirs = NerfstudioTorchHashEncoding(config, ours.table.detach())
    x = torch.from_numpy(points)
    start = time.perf_counter()
    lookup = hash_lookup(points, config)
    lookup_s = time.perf_counter() - start
    ids = torch.arange(n)
    per_level = (ours(lookup, ids[:2000]) - theirs(x[:2000])).abs().reshape(2000, config.num_levels, -1).amax(dim=(0, 2))
    # nerfstudio computes its level scalings in float32, we in float64: where floor() lands on the
    # other side of an integer the level's grid differs; every other level agrees to rounding
    differing = [i for i, d in enumerate(per_level.tolist()) if d > 1e-9]
    diff = per_level[[i for i in range(config.num_levels) if i not in differing]].max().item()

    upstream = torch.randn(n, config.output_dim, generator=torch.Generator().manual_seed(0))

    def fwd_bwd(module, *args):
        def step():  # the encoding's own forward and backward, given the gradient the MLP would send back
            module.zero_grad(set_to_none=False)  # as in training: gradients accumulate into kept buffers
            module(*args).backward(upstream)

        return step

    def fwd_bwd_loss(module, *args):
        def step():  # the same with a toy loss in the step (identical extra cost on both sides)
            module.zero_grad(set_to_none=False)
            module(*args).square().sum().backward()

        return step

    with torch.no_grad():
        t_fwd = _compare(lambda: theirs(x), lambda: ours(lookup, ids))
    t_both = _compare(fwd_bwd(theirs, x), fwd_bwd(ours, lookup, ids))
    t_loss = _compare(fwd_bwd_loss(theirs, x), fwd_bwd_loss(ours, lookup, ids))
    print(
        f"{n} points, L={config.num_levels} F={config.features_per_level} T=2^{config.log2_table_size}, "
        f"{torch.get_num_threads()} threads, {RUNS} alternating rounds (medians); "
        f"max |ours - nerfstudio| = {diff:.1e} on levels with the same scaling "
        f"(differ in float32 vs float64 scaling: levels {differing})"
    )
    print(f"{'':28} {'nerfstudio torch':>16} {'ours':>8} {'ratio':>7}")
    print(f"{'forward (s)':28} {t_fwd[0]:>16.3f} {t_fwd[1]:>8.3f} {t_fwd[2]:>6.1f}x")
    print(f"{'forward+backward (s)':28} {t_both[0]:>16.3f} {t_both[1]:>8.3f} {t_both[2]:>6.1f}x")
    print(f"{'  with a square().sum() loss':28} {t_loss[0]:>16.3f} {t_loss[1]:>8.3f} {t_loss[2]:>6.1f}x")
    print(f"one-off lookup for the avatar: {lookup_s:.2f} s")
    targets = gaussian_features(world)
    result = train_disentangler(points, targets, DisentanglerConfig(), TrainingConfig(epochs=6), progress=False)
    print(
        f"one training epoch over {n} Gaussians (default config, median of epochs 2-6): "
        f"{statistics.median(result.epoch_seconds[1:]):.2f} s"
    )
    print(f"speedup: {t_both[2]:.1f}")


if __name__ == "__main__":
    main()
