"""EWA splatting's projection step (Zwicker et al. 2002, as in 3DGS), vectorised in torch."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.sh import sh_to_rgb
from faceparts_pipeline.render.splats import Splats

LOW_PASS = 0.3  # pixels^2 added to every 2D covariance, as 3DGS does (anti-aliasing)


@dataclass(frozen=True)
class Projected:
    """Screen-space Gaussians that survive culling (numpy-ready float32)."""

    index: torch.Tensor  # (M,) into the input splats
    xy: torch.Tensor  # (M, 2) pixel centre
    depth: torch.Tensor  # (M,)
    conic: torch.Tensor  # (M, 3) inverse 2D covariance: a, b, c
    radius: torch.Tensor  # (M,) bounding radius in pixels (3 sigma)
    rgb: torch.Tensor  # (M, 3) view-dependent colour
    opacity: torch.Tensor  # (M,)


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``(N, 3, 3)`` of unit w-x-y-z quaternions."""
    w, x, y, z = q.unbind(-1)
    return torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        dim=-1,
    ).reshape(-1, 3, 3)


def covariances(splats: Splats) -> torch.Tensor:
    """World-space covariances ``R S S^T R^T`` ``(N, 3, 3)``."""
    m = quat_to_matrix(splats.quats) * splats.scales[:, None, :]
    return m @ m.transpose(1, 2)


def project(splats: Splats, camera: Camera, near: float = 0.01) -> Projected:
    """Project 3D Gaussians to the image: centre, conic, radius and colour; cull the invisible."""
    w2c = torch.as_tensor(camera.world_to_camera, dtype=torch.float32)
    rot, trans = w2c[:3, :3], w2c[:3, 3]
    cam = splats.means @ rot.T + trans
    z = cam[:, 2]
    keep = z > near
    index = torch.nonzero(keep).squeeze(1)
    cam, z = cam[keep], z[keep]
    # clamp the Jacobian's point to a little outside the frustum, as 3DGS does, for stable covariances
    lim_x = 1.3 * 0.5 * camera.width / camera.fx
    lim_y = 1.3 * 0.5 * camera.height / camera.fy
    tx = torch.clamp(cam[:, 0] / z, -lim_x, lim_x) * z
    ty = torch.clamp(cam[:, 1] / z, -lim_y, lim_y) * z
    zeros = torch.zeros_like(z)
    jac = torch.stack(
        [camera.fx / z, zeros, -camera.fx * tx / z**2, zeros, camera.fy / z, -camera.fy * ty / z**2], dim=-1
    ).reshape(-1, 2, 3)
    t = jac @ rot
    cov2d = t @ covariances(splats.subset(index)) @ t.transpose(1, 2)
    a = cov2d[:, 0, 0] + LOW_PASS
    b = cov2d[:, 0, 1]
    c = cov2d[:, 1, 1] + LOW_PASS
    det = a * c - b * b
    mid = 0.5 * (a + c)
    lam = mid + torch.sqrt(torch.clamp(mid * mid - det, min=0.1))
    radius = torch.ceil(3.0 * torch.sqrt(lam))
    xy = torch.stack([camera.fx * cam[:, 0] / z + camera.cx, camera.fy * cam[:, 1] / z + camera.cy], dim=1)
    on_screen = (
        (det > 0)
        & (xy[:, 0] + radius > 0)
        & (xy[:, 0] - radius < camera.width)
        & (xy[:, 1] + radius > 0)
        & (xy[:, 1] - radius < camera.height)
    )
    sel = torch.nonzero(on_screen).squeeze(1)
    index = index[sel]
    conic = torch.stack([c[sel], -b[sel], a[sel]], dim=1) / det[sel, None]
    means = splats.means[index]
    dirs = means - torch.as_tensor(camera.position, dtype=torch.float32)
    dirs = dirs / dirs.norm(dim=1, keepdim=True)
    rgb = sh_to_rgb(splats.sh[index], dirs)
    return Projected(index, xy[sel], z[sel], conic, radius[sel], rgb, splats.opacities[index])
