"""Synthetic GaussianAvatars-style avatars on the demo head, with a true part label per Gaussian.

Parts differ the way they do in real captures: skin, lips, eyes and clothing are flat, wide and
opaque; hair, beard, mustache and eyebrows are thin, elongated, semi-transparent and stand off the
surface. Everything is drawn from one seeded generator, so a seed gives the same avatar.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.demo import head_mesh as hm
from faceparts_pipeline.demo.motion import deform, motion_sequence, skin_weights
from faceparts_pipeline.demo.regions import face_regions
from faceparts_pipeline.globalize import face_frames
from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.rig import Rig

# One look per demo avatar. Hair contrasts with skin and clothing with both: the method groups
# Gaussians by appearance, so a blond on fair skin would blur hair into skin (as the paper notes
# for similar textures); the demo shows the method where it is meant to work.
LOOKS = [
    # skin, hair, iris, clothing
    ((0.93, 0.76, 0.64), (0.25, 0.15, 0.08), (0.22, 0.13, 0.06), (0.12, 0.22, 0.60)),
    ((0.85, 0.64, 0.50), (0.08, 0.06, 0.05), (0.12, 0.20, 0.32), (0.15, 0.50, 0.22)),
    ((0.72, 0.52, 0.39), (0.10, 0.07, 0.05), (0.25, 0.15, 0.07), (0.45, 0.20, 0.60)),
    ((0.66, 0.47, 0.35), (0.07, 0.05, 0.04), (0.20, 0.12, 0.05), (0.10, 0.48, 0.55)),
    ((0.96, 0.80, 0.70), (0.55, 0.22, 0.09), (0.25, 0.42, 0.30), (0.28, 0.28, 0.72)),
    ((0.78, 0.58, 0.45), (0.20, 0.12, 0.07), (0.28, 0.17, 0.08), (0.10, 0.40, 0.25)),
]
PART_SHARE = {
    "skin": 0.26,
    "hair": 0.30,
    "clothing": 0.16,
    "eyebrows": 0.03,
    "eyes": 0.035,
    "lips": 0.02,
    "beard": 0.13,
    "mustache": 0.03,
}
GROUND_TRUTH_PARTS = [
    "skin",
    "hair",
    "clothing",
    "left_eyebrow",
    "right_eyebrow",
    "left_eye",
    "right_eye",
    "lips",
    "beard",
    "mustache",
]


@dataclass(frozen=True)
class DemoSettings:
    """What the ``synthesize`` block says of each demo avatar (``count`` and ``prefix``, which the pipelines' structure
    depends on, are :class:`faceparts_pipeline.project_config.DemoIds`)."""

    gaussians_per_avatar: int = setting(50000, ge=1)
    timesteps: int = setting(24, ge=1)  # frames of the rig's motion
    seed: int = setting(7)


def demo_settings(synthesize: Mapping[str, Any] | None) -> DemoSettings:
    """The ``synthesize`` block as :class:`DemoSettings` (its ``count`` and ``prefix`` left to the pipelines' structure)."""
    given = {k: v for k, v in (synthesize or {}).items() if k not in ("count", "prefix")}
    return from_mapping(DemoSettings, given, "parameters_synthesize.yml", "synthesize")


@dataclass(frozen=True)
class Appearance:
    """Colours and facial hair of one demo avatar."""

    skin: tuple[float, float, float]
    hair: tuple[float, float, float]
    iris: tuple[float, float, float]
    cloth: tuple[float, float, float]
    lips: tuple[float, float, float]
    has_beard: bool
    has_mustache: bool
    hair_thickness: float


def facial_hair(index: int) -> tuple[bool, bool]:
    """Beard / mustache pattern over avatar indices: (B+M, none, B, M) repeating."""
    return [(True, True), (False, False), (True, False), (False, True)][index % 4]


def sample_appearance(rng: np.random.Generator, index: int) -> Appearance:
    skin, hair, iris, cloth = (np.array(c) for c in LOOKS[index % len(LOOKS)])
    if index >= len(LOOKS):  # later avatars vary the looks a little
        skin, hair, cloth = (np.clip(c * rng.uniform(0.9, 1.1, 3), 0, 1) for c in (skin, hair, cloth))
    beard, mustache = facial_hair(index)
    return Appearance(
        skin=tuple(skin),
        hair=tuple(hair),
        iris=tuple(iris),
        cloth=tuple(cloth),
        lips=tuple(np.clip(skin * np.array([0.95, 0.62, 0.62]) + np.array([0.05, 0.0, 0.02]), 0, 1)),
        has_beard=beard,
        has_mustache=mustache,
        hair_thickness=float(rng.uniform(0.003, 0.007)),
    )


@dataclass(frozen=True)
class DemoAvatar:
    gaussians: pd.DataFrame
    rig: Rig
    ground_truth: pd.DataFrame
    identity: hm.Identity
    appearance: Appearance


def build_rig(ident: hm.Identity, num_timesteps: int, regions: dict[str, np.ndarray]) -> tuple[Rig, hm.HeadMesh]:
    """The animated mesh of one identity: timestep 0 neutral, then the motion sequence."""
    mesh = hm.build_head(ident)
    weights = skin_weights(mesh)
    vertices = np.stack([deform(mesh, weights, pose) for pose in motion_sequence(num_timesteps)]).astype(np.float32)
    return Rig(faces=mesh.faces, vertices=vertices, regions=regions, neutral_timestep=0), mesh


def reference_regions() -> dict[str, np.ndarray]:
    """The topology's named regions, computed on the reference identity."""
    return face_regions(hm.build_head(hm.Identity()))


def _part_faces(regions: dict[str, np.ndarray], mesh: hm.HeadMesh, app: Appearance) -> dict[str, np.ndarray]:
    get = lambda *names: np.concatenate([regions.get(n, np.empty(0, int)) for n in names])
    eyes = {}
    for side in ("left", "right"):
        faces = regions[f"{side}_eye"]
        c = mesh.vertices[mesh.faces[faces]].mean(axis=1)
        centre = mesh.vertices[mesh.vertex_part == f"{side}_eye"][0] - np.array([0, 0, hm.EYE_RADIUS])
        d = c - centre
        alpha = np.arccos(np.clip(d[:, 2] / np.linalg.norm(d, axis=1), -1, 1))
        # only the cap that shows between the lids: captured avatars prune Gaussians nobody sees
        eyes[f"{side}_eye"] = faces[alpha < np.deg2rad(50)]
    skin_faces = np.setdiff1d(np.arange(len(mesh.faces)), get("left_eye", "right_eye", "clothing", "lips"))
    parts = {
        "skin": skin_faces,
        "hair": get("scalp"),
        "clothing": get("clothing"),
        "left_eyebrow": get("left_brow"),
        "right_eyebrow": get("right_brow"),
        **eyes,
        "lips": get("lips"),
    }
    if app.has_beard:
        parts["beard"] = get("beard_zone")
    if app.has_mustache:
        parts["mustache"] = get("mustache_zone")
    return parts


def _counts(parts: dict[str, np.ndarray], total: int) -> dict[str, int]:
    """Gaussians per part from the part shares (left/right parts split their share)."""
    share = {}
    for name in parts:
        base = name.split("_", 1)[-1] if name.startswith(("left_", "right_")) else name
        base = {"eyebrow": "eyebrows", "eye": "eyes"}.get(base, base)
        paired = name.startswith(("left_", "right_"))
        share[name] = PART_SHARE[base] * (0.5 if paired else 1.0)
    norm = sum(share.values())
    return {name: max(1, int(round(total * s / norm))) for name, s in share.items()}


def synthesize_avatar(avatar_id: str, index: int, num_gaussians: int, num_timesteps: int, seed: int) -> DemoAvatar:
    """One demo avatar: Gaussians bound to the identity's rig, and their true parts."""
    rng = np.random.default_rng([seed, index])
    ident = hm.sample_identity(rng)
    app = sample_appearance(rng, index)
    regions = reference_regions()
    rig, mesh = build_rig(ident, num_timesteps, regions)
    neutral = rig.vertices_at(rig.neutral_timestep).astype(np.float64)
    frames = face_frames(neutral, rig.faces)
    tri = neutral[rig.faces]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    parts = _part_faces(regions, mesh, app)
    counts = _counts(parts, num_gaussians)

    chunks, labels = [], []
    for name, faces in parts.items():
        n = counts[name]
        face = rng.choice(faces, size=n, p=areas[faces] / areas[faces].sum())
        chunks.append(_sample_part(name, face, n, tri, frames, areas[faces].sum(), app, mesh, rng))
        labels += [name] * n
    columns = {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
    table = gt.make_table(columns, avatar_id=avatar_id, sh_degree=3, frame="local")
    truth = pd.DataFrame({"part": pd.Categorical(labels, categories=GROUND_TRUTH_PARTS)})
    truth.attrs[gt.ATTR_AVATAR] = avatar_id
    return DemoAvatar(gaussians=table, rig=rig, ground_truth=truth, identity=ident, appearance=app)


# Shape statistics per part: (long sigma, thin sigma, normal standoff max, opacity range, SH-rest sigma)
_HAIRLIKE = {
    "hair": (0.0065, 0.00045, None, (0.35, 0.8), 0.12),
    "beard": (0.0032, 0.0003, 0.003, (0.4, 0.85), 0.10),
    "mustache": (0.0028, 0.0003, 0.004, (0.4, 0.85), 0.10),
    "left_eyebrow": (0.0026, 0.0003, 0.0015, (0.5, 0.9), 0.08),
    "right_eyebrow": (0.0026, 0.0003, 0.0015, (0.5, 0.9), 0.08),
}
_FLAT = {  # (spacing factor, normal sigma, opacity range, SH-rest sigma)
    "skin": (0.75, 0.00025, (0.9, 0.99), 0.03),
    "lips": (0.75, 0.0002, (0.9, 0.99), 0.06),
    "left_eye": (0.6, 0.0, (0.95, 0.995), 0.3),  # wet and specular: strongly view-dependent
    "right_eye": (0.6, 0.0, (0.95, 0.995), 0.3),
    "clothing": (0.85, 0.0003, (0.95, 0.995), 0.02),
}


def _flow_direction(name: str, points: np.ndarray) -> np.ndarray:
    if name.endswith("eyebrow"):
        return np.stack([np.sign(points[:, 0]), np.full(len(points), 0.15), np.zeros(len(points))], axis=1)
    if name == "mustache":
        return np.stack([0.7 * np.sign(points[:, 0]), -np.ones(len(points)), np.zeros(len(points))], axis=1)
    return np.tile([0.0, -1.0, -0.15], (len(points), 1))


def _sample_part(name, face, n, tri, frames, area, app, mesh, rng) -> dict[str, np.ndarray]:
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    t = tri[face]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    rot, k, centre = frames.rotations[face], frames.scales[face], frames.centers[face]
    mu = np.einsum("nji,nj->ni", rot, points - centre) / k[:, None]
    spacing = np.sqrt(area / n)
    if name in _HAIRLIKE:
        long_s, thin_s, standoff, opacity_range, sh_sigma = _HAIRLIKE[name]
        standoff = app.hair_thickness if standoff is None else standoff
        offset = standoff * rng.random(n) ** 0.8
        sigma = np.stack(
            [long_s * rng.lognormal(0, 0.25, n), thin_s * rng.lognormal(0, 0.2, n), thin_s * rng.lognormal(0, 0.2, n)], 1
        )
        flow = np.einsum("nji,nj->ni", rot, _flow_direction(name, points))  # flow in local coordinates
        psi = np.arctan2(-flow[:, 2], flow[:, 0]) + rng.normal(0, 0.25, n)
        tilt = rng.normal(0.25 if name == "hair" else 0.15, 0.15, n)
        colour = np.array(app.hair) * (0.8 if name.endswith("eyebrow") else 1.0)
        rgb = colour[None] * rng.lognormal(0, 0.12, (n, 1)) + rng.normal(0, 0.02, (n, 3))
    else:
        factor, normal_s, opacity_range, sh_sigma = _FLAT[name]
        offset = rng.normal(0, normal_s, n)
        tangent = factor * spacing * rng.lognormal(0, 0.2, (n, 2))
        # eye Gaussians are small blobs on the eyeball (normal_s 0: half their tangent size), others flat
        thickness = np.full(n, normal_s) if normal_s else 0.5 * tangent.min(axis=1)
        sigma = np.stack([tangent[:, 0], thickness, tangent[:, 1]], 1)
        psi, tilt = rng.uniform(0, np.pi, n), np.zeros(n)
        rgb = _flat_colour(name, points, app, mesh, rng)
    if name in ("left_eye", "right_eye"):
        lashes = _eyelashes(name, points, mesh)
        sigma[lashes] = np.stack(
            [0.0022 * rng.lognormal(0, 0.2, lashes.sum()), np.full(lashes.sum(), 0.00025), np.full(lashes.sum(), 0.00025)], 1
        )
        flow = np.einsum("nji,nj->ni", rot[lashes], np.tile([0.0, 1.0, 0.6], (lashes.sum(), 1)))
        psi[lashes] = np.arctan2(-flow[:, 2], flow[:, 0])
        tilt[lashes] = 0.5
        offset[lashes] = 0.0008 * rng.random(lashes.sum())
        rgb[lashes] = np.array(app.hair) * 0.5 + rng.normal(0, 0.02, (lashes.sum(), 3))
    mu[:, 1] += offset / k
    rgb = rgb * _baked_light(rot[:, :, 1])[:, None]
    quat = Rotation.from_euler("zy", np.stack([tilt, psi], 1)).as_quat(scalar_first=True)
    opacity = rng.uniform(*opacity_range, n)
    # view-dependent colour is mostly a change of brightness (sheen), a little of hue
    shared = rng.normal(0, sh_sigma, (n, 1, 15))
    rest = (shared + rng.normal(0, 0.25 * sh_sigma, (n, 3, 15))) * np.array([1.0] * 3 + [0.6] * 5 + [0.4] * 7)
    dc = gt.dc_from_rgb(np.clip(rgb, 0.01, 0.99))
    columns = {name_: mu[:, i] for i, name_ in enumerate(gt.POSITION)}
    columns.update({c: np.zeros(n) for c in gt.NORMAL})
    columns.update({c: dc[:, i] for i, c in enumerate(gt.F_DC)})
    columns.update({f"f_rest_{i}": rest.reshape(n, 45)[:, i] for i in range(45)})
    columns[gt.OPACITY] = np.log(opacity / (1 - opacity))
    columns.update({c: np.log(sigma[:, i] / k) for i, c in enumerate(gt.SCALE)})
    columns.update({c: quat[:, i] for i, c in enumerate(gt.ROTATION)})
    columns[gt.BINDING] = face
    return columns


def _eyelashes(name: str, points: np.ndarray, mesh: hm.HeadMesh) -> np.ndarray:
    """The upper rim of the visible eyeball, where the lashes are."""
    centre = mesh.vertices[mesh.vertex_part == name][0] - np.array([0, 0, hm.EYE_RADIUS])
    d = points - centre
    alpha = np.arccos(np.clip(d[:, 2] / np.linalg.norm(d, axis=1), -1, 1))
    return (alpha > np.deg2rad(40)) & (d[:, 1] > 0.3 * hm.EYE_RADIUS)


LIGHT = np.array([0.35, 0.55, 0.75]) / np.linalg.norm([0.35, 0.55, 0.75])


def _baked_light(normals: np.ndarray) -> np.ndarray:
    """Captured avatars carry the studio's shading in their colours: multi-view capture domes light
    evenly, so a soft key light from above-left over a strong ambient term."""
    return 0.72 + 0.32 * np.clip(normals @ LIGHT, 0.0, 1.0)


def _flat_colour(name, points, app, mesh, rng) -> np.ndarray:
    n = len(points)
    if name in ("left_eye", "right_eye"):
        centre = mesh.vertices[mesh.vertex_part == name][0] - np.array([0, 0, hm.EYE_RADIUS])
        d = points - centre
        alpha = np.arccos(np.clip(d[:, 2] / np.linalg.norm(d, axis=1), -1, 1))
        rgb = np.tile([0.42, 0.4, 0.38], (n, 1))  # sclera, as captured: in the shadow of the lids
        rgb[alpha < 0.68] = np.array(app.iris)
        rgb[alpha < 0.24] = 0.03
        return rgb + rng.normal(0, 0.015, (n, 3))
    base = {"skin": app.skin, "lips": app.lips, "clothing": app.cloth}[name]
    rgb = np.array(base)[None] * rng.lognormal(0, 0.04, (n, 1)) + rng.normal(0, 0.015, (n, 3))
    if name == "skin":  # a little warmth on the cheeks and nose, as real skin has
        warm = np.exp(-((np.abs(points[:, 0]) - 0.04) ** 2 + (points[:, 1] - hm.EYE_LEVEL + 0.025) ** 2) / 0.0004)
        rgb += warm[:, None] * np.array([0.04, -0.02, -0.02])
    if name == "clothing":  # fabric weave: faint stripes
        rgb *= 1 + 0.06 * np.sign(np.sin(points[:, 1] * 400))[:, None]
    return rgb
