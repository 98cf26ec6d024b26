"""EWA splatting's projection step (Zwicker et al. 2002, as in 3DGS): vectorised in torch (:func:`project`,
the reference) and fused per Gaussian in numba (:func:`project_cpu`, what the CPU renderer runs)."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import torch

from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.sh import C0, C1, C2, C3, sh_to_rgb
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


@dataclass(frozen=True)
class ScreenGaussians:
    """:class:`Projected` as numpy float32 arrays (``index`` int64), what the tile compositor reads."""

    index: np.ndarray
    xy: np.ndarray
    depth: np.ndarray
    conic: np.ndarray
    radius: np.ndarray
    rgb: np.ndarray
    opacity: np.ndarray

    def __len__(self) -> int:
        return int(self.index.shape[0])

    def take(self, rows: np.ndarray) -> ScreenGaussians:
        """The Gaussians at positions ``rows`` of this set (order kept)."""
        return ScreenGaussians(*(getattr(self, f)[rows] for f in _SCREEN_FIELDS))

    @staticmethod
    def concat(first: ScreenGaussians, second: ScreenGaussians, offset: int) -> ScreenGaussians:
        """``first`` then ``second``, whose ``index`` is shifted by ``offset`` (rows appended after ``first``'s avatar)."""
        parts = {f: np.concatenate([getattr(first, f), getattr(second, f)]) for f in _SCREEN_FIELDS}
        parts["index"][len(first) :] += offset
        return ScreenGaussians(**parts)


_SCREEN_FIELDS = ("index", "xy", "depth", "conic", "radius", "rgb", "opacity")


def project_cpu(splats: Splats, camera: Camera, near: float = 0.01) -> ScreenGaussians:
    """:func:`project` fused per Gaussian in numba (the same EWA maths and culling, ~10x faster on a CPU)."""
    w2c = np.asarray(camera.world_to_camera, dtype=np.float64)
    out = _project_kernel(
        splats.means.numpy(), splats.quats.numpy(), splats.scales.numpy(), splats.opacities.numpy(),
        np.ascontiguousarray(splats.sh.numpy()), w2c[:3, :3].copy(), w2c[:3, 3].copy(),
        np.asarray(camera.position, dtype=np.float64), float(camera.fx), float(camera.fy), float(camera.cx),
        float(camera.cy), int(camera.width), int(camera.height), float(near),
    )  # fmt: skip
    visible, xy, depth, conic, radius, rgb = out
    index = np.flatnonzero(visible)
    opacity = splats.opacities.numpy()[index].astype(np.float32)
    return ScreenGaussians(index, xy[index], depth[index], conic[index], radius[index], rgb[index], opacity)


@numba.njit(parallel=True, cache=True)
def _project_kernel(means, quats, scales, opacities, sh, rot, trans, eye, fx, fy, cx, cy, width, height, near):
    n = means.shape[0]
    visible = np.zeros(n, dtype=np.bool_)
    xy = np.zeros((n, 2), dtype=np.float32)
    depth = np.zeros(n, dtype=np.float32)
    conic = np.zeros((n, 3), dtype=np.float32)
    radius = np.zeros(n, dtype=np.float32)
    rgb = np.zeros((n, 3), dtype=np.float32)
    terms = sh.shape[1]
    lim_x = 1.3 * 0.5 * width / fx
    lim_y = 1.3 * 0.5 * height / fy
    for i in numba.prange(n):
        px, py, pz = means[i, 0], means[i, 1], means[i, 2]
        cam = np.empty(3)
        for r in range(3):
            cam[r] = rot[r, 0] * px + rot[r, 1] * py + rot[r, 2] * pz + trans[r]
        z = cam[2]
        if not z > near:
            continue
        tx = min(max(cam[0] / z, -lim_x), lim_x) * z
        ty = min(max(cam[1] / z, -lim_y), lim_y) * z
        # T = J @ W (2 x 3), J the EWA Jacobian at the clamped point
        t = np.empty((2, 3))
        for c in range(3):
            t[0, c] = fx / z * rot[0, c] - fx * tx / (z * z) * rot[2, c]
            t[1, c] = fy / z * rot[1, c] - fy * ty / (z * z) * rot[2, c]
        w, x, y, qz = quats[i, 0], quats[i, 1], quats[i, 2], quats[i, 3]
        m = np.empty((3, 3))  # R(q) with its columns scaled
        m[0, 0] = (1 - 2 * (y * y + qz * qz)) * scales[i, 0]
        m[0, 1] = 2 * (x * y - w * qz) * scales[i, 1]
        m[0, 2] = 2 * (x * qz + w * y) * scales[i, 2]
        m[1, 0] = 2 * (x * y + w * qz) * scales[i, 0]
        m[1, 1] = (1 - 2 * (x * x + qz * qz)) * scales[i, 1]
        m[1, 2] = 2 * (y * qz - w * x) * scales[i, 2]
        m[2, 0] = 2 * (x * qz - w * y) * scales[i, 0]
        m[2, 1] = 2 * (y * qz + w * x) * scales[i, 1]
        m[2, 2] = (1 - 2 * (x * x + y * y)) * scales[i, 2]
        tm = np.zeros((2, 3))  # T @ M; cov2d = (T M)(T M)^T
        for r in range(2):
            for c in range(3):
                tm[r, c] = t[r, 0] * m[0, c] + t[r, 1] * m[1, c] + t[r, 2] * m[2, c]
        a = tm[0, 0] ** 2 + tm[0, 1] ** 2 + tm[0, 2] ** 2 + LOW_PASS
        b = tm[0, 0] * tm[1, 0] + tm[0, 1] * tm[1, 1] + tm[0, 2] * tm[1, 2]
        c2 = tm[1, 0] ** 2 + tm[1, 1] ** 2 + tm[1, 2] ** 2 + LOW_PASS
        det = a * c2 - b * b
        mid = 0.5 * (a + c2)
        lam = mid + np.sqrt(max(mid * mid - det, 0.1))
        rad = np.ceil(3.0 * np.sqrt(lam))
        sx = fx * cam[0] / z + cx
        sy = fy * cam[1] / z + cy
        if not (det > 0 and sx + rad > 0 and sx - rad < width and sy + rad > 0 and sy - rad < height):
            continue
        visible[i] = True
        xy[i, 0], xy[i, 1], depth[i], radius[i] = sx, sy, z, rad
        conic[i, 0], conic[i, 1], conic[i, 2] = c2 / det, -b / det, a / det
        dx, dy, dz = px - eye[0], py - eye[1], pz - eye[2]
        norm = np.sqrt(dx * dx + dy * dy + dz * dz)
        basis = _sh_basis(dx / norm, dy / norm, dz / norm, terms)
        for ch in range(3):
            value = 0.5
            for k in range(terms):
                value += basis[k] * sh[i, k, ch]
            rgb[i, ch] = max(value, 0.0)
    return visible, xy, depth, conic, radius, rgb


@numba.njit(cache=True)
def _sh_basis(x, y, z, terms):
    """:func:`faceparts_pipeline.render.sh.sh_basis` for one direction."""
    out = np.empty(terms)
    out[0] = C0
    if terms > 1:
        out[1], out[2], out[3] = -C1 * y, C1 * z, -C1 * x
    if terms > 4:
        xx, yy, zz, xy, yz, xz = x * x, y * y, z * z, x * y, y * z, x * z
        out[4] = C2[0] * xy
        out[5] = C2[1] * yz
        out[6] = C2[2] * (2 * zz - xx - yy)
        out[7] = C2[3] * xz
        out[8] = C2[4] * (xx - yy)
        if terms > 9:
            out[9] = C3[0] * y * (3 * xx - yy)
            out[10] = C3[1] * xy * z
            out[11] = C3[2] * y * (4 * zz - xx - yy)
            out[12] = C3[3] * z * (2 * zz - 3 * xx - 3 * yy)
            out[13] = C3[4] * x * (4 * zz - xx - yy)
            out[14] = C3[5] * z * (xx - yy)
            out[15] = C3[6] * x * (xx - 3 * yy)
    return out
