"""``render(splats, camera) -> image``: EWA projection and tile compositing, both in numba.

On a machine with CUDA and the optional ``gsplat`` extra, ``backend="auto"`` hands the frame to
gsplat's rasteriser instead; the CPU path never needs either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.projection import ScreenGaussians, project_cpu
from faceparts_pipeline.render.rasterize import TILE, bin_gaussians, composite
from faceparts_pipeline.render.splats import Splats


@dataclass(frozen=True)
class Image:
    """A rendered frame: float RGB in 0..1 (background included) and coverage alpha."""

    rgb: np.ndarray  # (H, W, 3) float32
    alpha: np.ndarray  # (H, W) float32

    def to_uint8(self) -> np.ndarray:
        return (np.clip(self.rgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def gsplat_available() -> bool:
    if not torch.cuda.is_available():
        return False
    try:
        import gsplat  # noqa: F401, PLC0415 - optional CUDA extra
    except ImportError:
        return False
    return True


def render(
    splats: Splats,
    camera: Camera,
    background: tuple[float, float, float] = (1.0, 1.0, 1.0),
    backend: str = "auto",
) -> Image:
    """Render Gaussians seen by ``camera`` over a flat ``background`` colour."""
    if backend not in ("auto", "cpu", "gsplat"):
        raise ValueError(f"render backend: expected 'auto', 'cpu' or 'gsplat', found {backend!r}")
    if backend == "gsplat" or (backend == "auto" and gsplat_available()):
        return _render_gsplat(splats, camera, background)
    bg = np.asarray(background, dtype=np.float32)
    if len(splats) == 0:
        return Image(
            np.broadcast_to(bg, (camera.height, camera.width, 3)).copy(), np.zeros((camera.height, camera.width), np.float32)
        )
    return composite_screen(project_cpu(splats, camera), camera, bg)


def composite_screen(screen: ScreenGaussians, camera: Camera, background: np.ndarray) -> Image:
    """Depth-sort, bin and composite projected Gaussians into a frame (the CPU path after projection)."""
    order = np.argsort(screen.depth, kind="stable").astype(np.int64)
    offsets, ids = bin_gaussians(screen.xy, screen.radius, order, camera.width, camera.height, TILE)
    rgb, alpha = composite(
        offsets, ids, screen.xy, screen.conic, screen.radius, screen.rgb, screen.opacity,
        camera.width, camera.height, TILE, np.asarray(background, dtype=np.float32),
    )  # fmt: skip
    return Image(rgb, alpha)


def _render_gsplat(
    splats: Splats, camera: Camera, background: tuple[float, float, float]
) -> Image:  # pragma: no cover - CUDA only
    from gsplat import rasterization  # noqa: PLC0415 - optional CUDA extra

    device = torch.device("cuda")
    k = torch.tensor([[camera.fx, 0, camera.cx], [0, camera.fy, camera.cy], [0, 0, 1]], dtype=torch.float32, device=device)
    degree = int(round(splats.sh.shape[1] ** 0.5)) - 1
    colours, alphas, _ = rasterization(
        splats.means.to(device),
        splats.quats.to(device),
        splats.scales.to(device),
        splats.opacities.to(device),
        splats.sh.to(device),
        torch.as_tensor(camera.world_to_camera, dtype=torch.float32, device=device)[None],
        k[None],
        camera.width,
        camera.height,
        sh_degree=degree,
        backgrounds=torch.tensor([background], dtype=torch.float32, device=device),
    )
    return Image(colours[0].clamp(0, 1).cpu().numpy(), alphas[0, ..., 0].cpu().numpy())
