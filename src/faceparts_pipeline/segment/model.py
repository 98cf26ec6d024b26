"""The FaceParts disentangler: hash grid -> MLP -> k-way bottleneck (Gumbel-Softmax) -> decoder.

After training only the encoder half matters: each Gaussian's label is the argmax of its
bottleneck logits. ``use_hash_grid=False`` (raw xyz) and ``gumbel=False`` (plain softmax) are the
paper's ablations.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.segment.features import FEATURE_DIM
from faceparts_pipeline.segment.hashgrid import HashGridConfig, HashGridEncoding, HashLookup, hash_lookup


@dataclass(frozen=True)
class DisentanglerConfig:
    """Architecture of the network (the paper's defaults)."""

    k: int = setting(3, ge=1)  # bottleneck channels
    hidden: int = setting(256, ge=1)
    use_hash_grid: bool = setting(True)  # false: raw xyz input (ablation)
    gumbel: bool = setting(True)  # false: plain softmax (ablation)
    hash_grid: HashGridConfig = setting(HashGridConfig())
    seed: int = setting(0)

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> DisentanglerConfig:
        """A checkpoint's ``model_config`` (:meth:`as_dict`) as the config it was."""
        return from_mapping(cls, values, "checkpoint", "model_config")


@dataclass(frozen=True)
class PointInputs:
    """Fixed per-avatar inputs: normalised centres and (for the hash grid) their precomputed lookup."""

    xyz: torch.Tensor  # (N, 3) in [0, 1]
    lookup: HashLookup | None

    @classmethod
    def build(cls, xyz: np.ndarray, config: DisentanglerConfig) -> PointInputs:
        lookup = hash_lookup(xyz, config.hash_grid) if config.use_hash_grid else None
        return cls(torch.from_numpy(np.ascontiguousarray(xyz, dtype=np.float32)), lookup)

    def __len__(self) -> int:
        return int(self.xyz.shape[0])


class Disentangler(nn.Module):
    """Maps Gaussian centres to their 56 features through a k-channel bottleneck."""

    def __init__(self, config: DisentanglerConfig) -> None:
        super().__init__()
        if config.k < 2:
            raise ValueError(f"segment parameter 'k': expected a bottleneck of at least 2 channels, found {config.k}")
        self.config = config
        # the model's own random stream (initial weights, then the Gumbel noise), never torch's global one: two
        # models trained at once in one process (threads of a Dask worker) would otherwise draw from each other's.
        # It is the stream torch.manual_seed(seed) gave before, drawn in the same order: the same numbers.
        self._generators = {"cpu": torch.Generator().manual_seed(config.seed)}
        self.encoding = HashGridEncoding(config.hash_grid, seed=config.seed) if config.use_hash_grid else None
        width = self.encoding.output_dim if self.encoding is not None else 3
        d = config.hidden
        self.encoder = nn.Sequential(self._linear(width, d), nn.ReLU(), self._linear(d, d), nn.ReLU(), self._linear(d, config.k))
        self.decoder = nn.Sequential(self._linear(config.k, d), nn.ReLU(), self._linear(d, FEATURE_DIM))

    def _linear(self, n_in: int, n_out: int) -> nn.Linear:
        """``nn.Linear`` with its default initialisation (``reset_parameters``) drawn from the model's generator."""
        layer = nn.utils.skip_init(nn.Linear, n_in, n_out)
        generator = self._generators["cpu"]
        nn.init.kaiming_uniform_(layer.weight, a=math.sqrt(5), generator=generator)
        bound = 1 / math.sqrt(n_in) if n_in > 0 else 0
        nn.init.uniform_(layer.bias, -bound, bound, generator=generator)
        return layer

    def _generator(self, device: torch.device) -> torch.Generator:
        """The model's generator on ``device`` (another device's starts from the seed, as the global one did)."""
        key = str(device)
        if key not in self._generators:
            self._generators[key] = torch.Generator(device=device).manual_seed(self.config.seed)
        return self._generators[key]

    def logits(self, inputs: PointInputs, ids: torch.Tensor) -> torch.Tensor:
        """Bottleneck logits of the points ``ids``."""
        if self.encoding is not None:
            encoded = self.encoding(inputs.lookup, ids.cpu())
        else:
            encoded = inputs.xyz[ids.cpu()]
        return self.encoder(encoded.to(self.encoder[0].weight.device))

    def bottleneck(self, logits: torch.Tensor, tau: float, hard: bool = False) -> torch.Tensor:
        """Channel weights: Gumbel-Softmax while training (torch's formula, the model's noise), or plain softmax.

        ``hard`` gives one-hot samples with the soft sample's gradient (straight-through).
        """
        if self.config.gumbel:  # nn.functional.gumbel_softmax, line for line, with the noise from our generator
            noise = torch.empty_like(logits, memory_format=torch.legacy_contiguous_format)
            gumbels = -noise.exponential_(generator=self._generator(logits.device)).log()  # ~Gumbel(0, 1)
            y_soft = ((logits + gumbels) / tau).softmax(-1)
            if not hard:
                return y_soft
            index = y_soft.max(-1, keepdim=True)[1]
            y_hard = torch.zeros_like(logits, memory_format=torch.legacy_contiguous_format).scatter_(-1, index, 1.0)
            return y_hard - y_soft.detach() + y_soft
        probs = torch.softmax(logits / tau, dim=-1)
        if hard:
            one_hot = nn.functional.one_hot(probs.argmax(dim=-1), probs.shape[-1]).to(probs.dtype)
            return one_hot - probs.detach() + probs
        return probs

    def forward(
        self, inputs: PointInputs, ids: torch.Tensor, tau: float, hard: bool = False
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Reconstructed features and bottleneck weights of the points ``ids``."""
        # the bottleneck samples in float32 also under bf16 autocast (a no-op for float32 logits)
        probs = self.bottleneck(self.logits(inputs, ids).float(), tau, hard)
        return self.decoder(probs), probs

    @torch.no_grad()
    def label(self, inputs: PointInputs, batch_size: int = 65536) -> np.ndarray:
        """Each point's channel: argmax of its logits (no Gumbel noise)."""
        out = []
        for start in range(0, len(inputs), batch_size):
            ids = torch.arange(start, min(start + batch_size, len(inputs)))
            out.append(self.logits(inputs, ids).argmax(dim=1).cpu())
        return torch.cat(out).numpy().astype(np.int32)
