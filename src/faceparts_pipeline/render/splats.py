"""Activated, global Gaussians ready to render: centres, unit quaternions, scales, opacities, SH."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from faceparts_pipeline import gaussian_table as gt


@dataclass(frozen=True)
class Splats:
    """Gaussians in world space (float32 tensors): what a rasteriser consumes."""

    means: torch.Tensor  # (N, 3)
    quats: torch.Tensor  # (N, 4) w, x, y, z, unit
    scales: torch.Tensor  # (N, 3) activated (exp)
    opacities: torch.Tensor  # (N,) activated (sigmoid)
    sh: torch.Tensor  # (N, K, 3), K = (degree + 1)^2

    def __len__(self) -> int:
        return int(self.means.shape[0])

    def subset(self, index: np.ndarray | torch.Tensor) -> Splats:
        index = torch.as_tensor(index)
        return Splats(self.means[index], self.quats[index], self.scales[index], self.opacities[index], self.sh[index])

    def with_colours(self, rgb: np.ndarray | torch.Tensor) -> Splats:
        """The same Gaussians drawn in flat colours (``(N, 3)`` in 0..1), e.g. to show labels."""
        rgb = torch.as_tensor(np.asarray(rgb), dtype=torch.float32)
        sh = torch.zeros((len(self), 1, 3), dtype=torch.float32)
        sh[:, 0] = (rgb - 0.5) / gt.SH_C0
        return Splats(self.means, self.quats, self.scales, self.opacities, sh)


def splats_from_table(table: pd.DataFrame) -> Splats:
    """Activate a *global* Gaussian table (see :func:`faceparts_pipeline.globalize.globalize`)."""
    if table.attrs.get(gt.ATTR_FRAME, "global") != "global":
        raise ValueError(f"{table.attrs.get(gt.ATTR_SOURCE, 'table')}: render needs global Gaussians; globalize the table first")
    degree = gt.sh_degree_of(table)
    n = len(table)
    f = lambda cols: torch.from_numpy(np.array(table[cols].to_numpy(dtype=np.float32), copy=True))
    quats = f(gt.ROTATION)
    quats = quats / quats.norm(dim=1, keepdim=True)
    rest_count = (degree + 1) ** 2 - 1
    sh = torch.empty((n, rest_count + 1, 3), dtype=torch.float32)
    sh[:, 0] = f(gt.F_DC)
    if rest_count:
        sh[:, 1:] = f(gt.rest_columns(degree)).reshape(n, 3, rest_count).transpose(1, 2)  # channel-major on disk
    return Splats(
        means=f(gt.POSITION),
        quats=quats,
        scales=torch.exp(f(gt.SCALE)),
        opacities=torch.sigmoid(f([gt.OPACITY])[:, 0]),
        sh=sh,
    )
