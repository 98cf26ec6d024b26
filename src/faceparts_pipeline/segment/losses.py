"""The appendix's bottleneck losses (both off by default, as in the paper's main results)."""

from __future__ import annotations

import math

import torch


def sparsity_loss(probs: torch.Tensor, eps: float = 1e-9) -> torch.Tensor:
    """Mean per-sample entropy of the bottleneck: low when each Gaussian picks one channel."""
    return -(probs * torch.log(probs + eps)).sum(dim=1).mean()


def usage_loss(probs: torch.Tensor, eps: float = 1e-9) -> torch.Tensor:
    """``log k - H(u)``: penalises uneven use of the channels over the batch.

    The appendix defines ``u`` with hard argmax counts, which have no gradient; this uses the batch
    mean of the probabilities, the usual differentiable stand-in (equal to the counts for one-hot p).
    """
    usage = probs.mean(dim=0)
    return math.log(probs.shape[1]) + (usage * torch.log(usage + eps)).sum()
