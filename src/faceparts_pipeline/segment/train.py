"""Training the disentangler: Adam on MSE (+ optional usage / sparsity terms), tau annealed to hard."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

from faceparts_pipeline.segment.losses import sparsity_loss, usage_loss
from faceparts_pipeline.segment.model import Disentangler, DisentanglerConfig, PointInputs


@dataclass(frozen=True)
class TrainingConfig:
    """Optimisation settings; tau goes geometrically from ``tau_start`` to ``tau_end``."""

    epochs: int = 40
    batch_size: int = 8192
    lr: float = 1e-3  # MLPs
    table_lr: float = 1e-2  # hash tables (Instant-NGP trains its tables faster than its MLP)
    tau_start: float = 1.0
    tau_end: float = 0.1
    hard_from: float = 0.5  # fraction of the epochs after which samples are one-hot (straight-through)
    usage_weight: float = 0.0
    sparsity_weight: float = 0.0
    seed: int = 0

    def as_dict(self) -> dict:
        return asdict(self)

    def tau(self, epoch: int) -> float:
        if self.epochs <= 1:
            return self.tau_end
        return self.tau_start * (self.tau_end / self.tau_start) ** (epoch / (self.epochs - 1))


@dataclass
class TrainingResult:
    model: Disentangler
    loss_history: list[float]  # mean total loss per epoch
    mse_history: list[float]
    channel_usage: np.ndarray  # fraction of Gaussians per channel (argmax labels)
    epoch_seconds: list[float]


def _optimizer(model: Disentangler, config: TrainingConfig) -> torch.optim.Optimizer:
    table = [p for n, p in model.named_parameters() if n.startswith("encoding.")]
    mlp = [p for n, p in model.named_parameters() if not n.startswith("encoding.")]
    groups = [{"params": mlp, "lr": config.lr}] + ([{"params": table, "lr": config.table_lr}] if table else [])
    # eps as Instant-NGP uses for hash tables; fused Adam is ~6x faster on the 16.8M-entry tables
    try:
        return torch.optim.Adam(groups, eps=1e-15, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam(groups, eps=1e-15)


def train_disentangler(
    xyz: np.ndarray,
    targets: np.ndarray,
    model_config: DisentanglerConfig,
    config: TrainingConfig,
    desc: str = "disentangler",
    progress: bool = True,
) -> TrainingResult:
    """Fit the disentangler to one avatar's Gaussians; same inputs and seeds give the same model."""
    if len(xyz) != len(targets):
        raise ValueError(f"{len(xyz)} positions but {len(targets)} feature rows")
    if config.epochs < 1 or config.batch_size < 1:
        raise ValueError("segment training: epochs and batch_size must be positive")
    torch.manual_seed(config.seed)
    inputs = PointInputs.build(xyz, model_config)
    # CUDA when present (the hash grid then runs as plain torch ops); the CPU path needs nothing more
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    model = Disentangler(model_config).to(device)
    target = torch.from_numpy(np.ascontiguousarray(targets, dtype=np.float32)).to(device)
    optimizer = _optimizer(model, config)
    generator = torch.Generator().manual_seed(config.seed)
    n = len(inputs)
    losses, mses, seconds = [], [], []
    bar = tqdm(range(config.epochs), desc=desc, unit="epoch", disable=not progress, leave=False)
    for epoch in bar:
        started = time.perf_counter()
        tau = config.tau(epoch)
        hard = epoch >= config.hard_from * config.epochs
        order = torch.randperm(n, generator=generator)
        total = mse_total = 0.0
        for start in range(0, n, config.batch_size):
            ids = order[start : start + config.batch_size].sort().values  # sorted ids: cache-friendly gathers
            recon, probs = model(inputs, ids, tau, hard)
            mse = torch.mean((recon - target[ids.to(device)]) ** 2)
            loss = mse
            if config.usage_weight:
                loss = loss + config.usage_weight * usage_loss(probs)
            if config.sparsity_weight:
                loss = loss + config.sparsity_weight * sparsity_loss(probs)
            optimizer.zero_grad(set_to_none=False)  # keep the table's gradient buffer; zero it in place
            loss.backward()
            optimizer.step()
            total += float(loss.detach()) * len(ids)
            mse_total += float(mse.detach()) * len(ids)
        losses.append(total / n)
        mses.append(mse_total / n)
        seconds.append(time.perf_counter() - started)
        bar.set_postfix(loss=f"{losses[-1]:.4f}", tau=f"{tau:.2f}")
        if not math.isfinite(losses[-1]):
            raise FloatingPointError(f"{desc}: training diverged at epoch {epoch} (loss {losses[-1]}); lower segment.lr")
    labels = model.label(inputs)
    usage = np.bincount(labels, minlength=model_config.k) / n
    model = model.cpu()
    return TrainingResult(model, losses, mses, usage, seconds)
