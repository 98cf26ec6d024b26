"""The FaceParts disentangler: hash grid -> MLP -> k-way bottleneck (Gumbel-Softmax) -> decoder.

After training only the encoder half matters: each Gaussian's label is the argmax of its
bottleneck logits. ``use_hash_grid=False`` (raw xyz) and ``gumbel=False`` (plain softmax) are the
paper's ablations.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
import torch
from torch import nn

from faceparts_pipeline.segment.features import FEATURE_DIM
from faceparts_pipeline.segment.hashgrid import HashGridConfig, HashGridEncoding, HashLookup, hash_lookup


@dataclass(frozen=True)
class DisentanglerConfig:
    """Architecture of the network (the paper's defaults)."""

    k: int = 3
    hidden: int = 256
    use_hash_grid: bool = True
    gumbel: bool = True
    hash_grid: HashGridConfig = field(default_factory=HashGridConfig)
    seed: int = 0

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, values: dict) -> DisentanglerConfig:
        values = dict(values)
        values["hash_grid"] = HashGridConfig(**values.get("hash_grid", {}))
        return cls(**values)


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
        torch.manual_seed(config.seed)
        self.encoding = HashGridEncoding(config.hash_grid, seed=config.seed) if config.use_hash_grid else None
        width = self.encoding.output_dim if self.encoding is not None else 3
        d = config.hidden
        self.encoder = nn.Sequential(nn.Linear(width, d), nn.ReLU(), nn.Linear(d, d), nn.ReLU(), nn.Linear(d, config.k))
        self.decoder = nn.Sequential(nn.Linear(config.k, d), nn.ReLU(), nn.Linear(d, FEATURE_DIM))

    def logits(self, inputs: PointInputs, ids: torch.Tensor) -> torch.Tensor:
        """Bottleneck logits of the points ``ids``."""
        if self.encoding is not None:
            encoded = self.encoding(inputs.lookup, ids.cpu())
        else:
            encoded = inputs.xyz[ids.cpu()]
        return self.encoder(encoded.to(self.encoder[0].weight.device))

    def bottleneck(self, logits: torch.Tensor, tau: float, hard: bool = False) -> torch.Tensor:
        """Channel weights: Gumbel-Softmax while training (torch's own), or plain softmax.

        ``hard`` gives one-hot samples with the soft sample's gradient (straight-through).
        """
        if self.config.gumbel:
            return nn.functional.gumbel_softmax(logits, tau=tau, hard=hard)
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
