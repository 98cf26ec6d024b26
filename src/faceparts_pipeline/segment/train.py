"""Training the disentangler: Adam on MSE (+ optional usage / sparsity terms), tau annealed to hard.

Training stops once the loss has settled in the hard phase (:meth:`TrainingConfig.settled`) rather
than always running ``epochs``, which stays the most it runs and the length of the tau schedule.
``cpu_bf16`` runs the MLPs in bf16 autocast on the CPU (tables, loss and optimiser stay float32; off
by default: it moves real-head scores by up to 0.04 either way); CUDA runs as before.
Denormal floats are flushed to zero in every thread (:func:`flush_denormals`): as tau falls, the
Gumbel-Softmax's tiny probabilities turn the backward's matmuls denormal and an epoch slowed from 0.9 s
to 4 s (100k); and a thread that kept them computed its share of a batch otherwise than one that did not.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import asdict, dataclass

import numpy as np
import torch
from tqdm.auto import tqdm

from faceparts_pipeline.parameters import setting, validate
from faceparts_pipeline.segment.losses import sparsity_loss, usage_loss
from faceparts_pipeline.segment.model import Disentangler, DisentanglerConfig, PointInputs

log = logging.getLogger(__name__)
PARAMS_FILE = "parameters_segment.yml"


@dataclass(frozen=True)
class TrainingConfig:
    """Optimisation settings; tau goes geometrically from ``tau_start`` to ``tau_end``."""

    epochs: int = setting(40, ge=1)  # the most it runs, and the length of the tau schedule
    batch_size: int = setting(8192, ge=1)
    lr: float = setting(1e-3, gt=0)  # MLPs
    table_lr: float = setting(1e-2, gt=0)  # hash tables (Instant-NGP trains its tables faster than its MLP)
    tau_start: float = setting(1.0, gt=0)
    tau_end: float = setting(0.1, gt=0)
    hard_from: float = setting(0.5, ge=0, le=1)  # fraction of the epochs after which samples are one-hot (straight-through)
    usage_weight: float = setting(0.0, ge=0)
    sparsity_weight: float = setting(0.0, ge=0)
    seed: int = setting(0)
    # stop once the loss has settled in the hard phase: no epoch among the last `stop_patience` beat the best
    # earlier hard-phase epoch by more than `stop_min_delta` (relative), and at least `min_epochs` ran;
    # stop_patience 0 = never stop early. (The soft phase is never judged: on real heads the loss plateaus
    # there at tau ~0.3 and falls again once samples are hard, with the brows and beard forming late.)
    stop_patience: int = setting(5, ge=0)
    stop_min_delta: float = setting(0.01, ge=0, lt=1)
    min_epochs: int = setting(10, ge=0)
    cpu_bf16: bool = setting(False)  # MLP matmuls in bf16 autocast on the CPU (labels then differ slightly: see README)

    def as_dict(self) -> dict:
        return asdict(self)

    def tau(self, epoch: int) -> float:
        if self.epochs <= 1:
            return self.tau_end
        return self.tau_start * (self.tau_end / self.tau_start) ** (epoch / (self.epochs - 1))

    def hard_start(self) -> int:
        """The first epoch with one-hot (straight-through) samples."""
        return math.ceil(self.hard_from * self.epochs)

    def settled(self, losses: list[float]) -> bool:
        """Whether the per-epoch losses so far say training is done (deterministic: same losses, same answer)."""
        p = self.stop_patience
        hard = losses[self.hard_start() :]
        if p < 1 or len(losses) < self.min_epochs or len(hard) < p + 1:
            return False
        before, recent = min(hard[:-p]), min(hard[-p:])
        return recent > before * (1.0 - self.stop_min_delta)


@dataclass
class TrainingResult:
    model: Disentangler
    loss_history: list[float]  # mean total loss per epoch
    mse_history: list[float]
    channel_usage: np.ndarray  # fraction of Gaussians per channel (argmax labels)
    epoch_seconds: list[float]
    stopped_early: bool = False  # the loss settled before ``epochs``


def _optimizer(model: Disentangler, config: TrainingConfig) -> torch.optim.Optimizer:
    table = [p for n, p in model.named_parameters() if n.startswith("encoding.")]
    mlp = [p for n, p in model.named_parameters() if not n.startswith("encoding.")]
    groups = [{"params": mlp, "lr": config.lr}] + ([{"params": table, "lr": config.table_lr}] if table else [])
    # eps as Instant-NGP uses for hash tables; fused Adam is ~6x faster on the 16.8M-entry tables
    try:
        return torch.optim.Adam(groups, eps=1e-15, fused=True)
    except (RuntimeError, TypeError):
        return torch.optim.Adam(groups, eps=1e-15)


def flush_denormals() -> bool:
    """Flush denormal floats to zero (and read them as zero) in this thread and every thread it starts from now on.

    The flag is per thread, and a new thread inherits its starter's (POSIX: the floating-point environment
    is inherited), so it is set once per process before torch's and numba's thread pools start: by the
    Kedro session's start (:class:`~faceparts_pipeline.hooks.DenormalsHook`), a Dask worker's start and
    each training. Set only around the training, a pool thread started earlier kept denormals: its share
    of each batch was computed otherwise (a 2-thread training gave 133 of 50k
    Gaussians other labels than a 1-thread one, and took 272 s against 194 s flushed in both threads, on a
    loaded 2-core machine). Values below 1.2e-38 become 0. False where the CPU has no
    such flag.
    """
    return bool(torch.set_flush_denormal(True))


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
    validate(config, PARAMS_FILE, "segment.training")
    inputs = PointInputs.build(xyz, model_config)
    # CUDA when present (the hash grid then runs as plain torch ops); the CPU path needs nothing more
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    model = Disentangler(model_config).to(device)
    target = torch.from_numpy(np.ascontiguousarray(targets, dtype=np.float32)).to(device)
    optimizer = _optimizer(model, config)
    generator = torch.Generator().manual_seed(config.seed)
    n = len(inputs)
    bf16 = config.cpu_bf16 and device.type == "cpu"
    losses, mses, seconds = [], [], []
    stopped = False
    flush_denormals()  # this thread; pools started before it keep theirs (see flush_denormals)
    bar = tqdm(range(config.epochs), desc=desc, unit="epoch", disable=not progress, leave=False)
    for epoch in bar:
        started = time.perf_counter()
        tau = config.tau(epoch)
        hard = epoch >= config.hard_start()
        order = torch.randperm(n, generator=generator)
        total = mse_total = 0.0
        for start in range(0, n, config.batch_size):
            ids = order[start : start + config.batch_size].sort().values  # sorted ids: cache-friendly gathers
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                recon, probs = model(inputs, ids, tau, hard)
            recon, probs = recon.float(), probs.float()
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
        if epoch + 1 < config.epochs and config.settled(losses):
            stopped = True
            log.info(
                "%s: loss settled at epoch %d (no epoch of the last %d beat the hard phase's earlier best %.5f by %.1f%%): "
                "stopped, %d of %d epochs saved",
                desc, epoch, config.stop_patience, min(losses[config.hard_start() : -config.stop_patience]),
                100 * config.stop_min_delta,
                config.epochs - epoch - 1, config.epochs,
            )  # fmt: skip
            break
    bar.close()
    labels = model.label(inputs)
    usage = np.bincount(labels, minlength=model_config.k) / n
    model = model.cpu()
    return TrainingResult(model, losses, mses, usage, seconds, stopped)
