"""Grow a catalogue style on a head the way LAM draws hair: the head's own Gaussians under the style's mask made
hair-coloured, opaque, standing off the skin, elongated along the hair's growth, with a soft, noisy edge.

Clearing (bald, clean-shaven, and a style's ``clears`` before it grows) is the reverse: the cleared Gaussians take
the colour and opacity of the skin around them and lie flat on their own triangle. Every Gaussian that changes is
relabelled exactly once in the variant's truth: the part it now draws.
"""

from __future__ import annotations

import logging
import zlib
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize, localize
from faceparts_pipeline.render.framing import HeadFrame, head_frame
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.testbed.catalogue import COLOURS, DARK_STRANDS, HEAD_SIZE_MM, Style
from faceparts_pipeline.testbed.masks import (
    chart,
    edge_probability,
    outer_layer,
    outward,
    radial,
    region_distance,
    seen_gaussians,
    symmetric_outline,
)

log = logging.getLogger(__name__)
SKIN = "skin"
_SKIN_NEIGHBOURS = 32  # skin Gaussians a cleared Gaussian takes its colour and opacity from (the lighter half of them)
_LOOSE_MM = 4.0  # bald: skin Gaussians standing this far off their triangle near the hair (LAM's blur round it) lie flat too
_NEAR_HAIR_MM = 15.0
_FLAT_MM = 0.1  # thickness of a cleared (flattened) Gaussian, and of a hair strand across the skin
_STRAND_SIGMAS = 3.0  # a strand's visible length is about this many standard deviations
_MIN_FACING = -0.25  # hair grows on skin facing out of the head (the chin's underside faces down: about 0)
_MAX_GAP_MM = 6.0  # the widest gap between neighbours a strand grows to cover


@dataclass(frozen=True)
class GrownHead:
    """A variant: its Gaussians (in the input's frame and order), its truth and which Gaussians changed."""

    table: pd.DataFrame
    truth: pd.DataFrame  # gaussian (int32), part (str): the base truth with every changed Gaussian relabelled
    changed: np.ndarray  # (N,) bool
    counts: dict[str, int]  # changed Gaussians per new label


def variant_seed(seed: int, head: str, style: str, colour: str) -> np.random.SeedSequence:
    """The random stream of one variant: the catalogue's seed and the variant's names (stable across runs)."""
    return np.random.SeedSequence([int(seed), *(zlib.crc32(s.encode()) for s in (head, style, colour))])


def truth_labels(truth: pd.DataFrame, count: int, source: str = "ground_truth") -> np.ndarray:
    """The base truth's part per Gaussian: ``part`` in row order (the demo heads), or with a ``gaussian`` id column
    (the real heads), checked to hold one row per Gaussian ``0..count-1``."""
    if "part" not in truth.columns:
        raise ValueError(f"{source}: missing column 'part' (expected one part label per Gaussian)")
    ids = truth["gaussian"].to_numpy() if "gaussian" in truth.columns else np.arange(len(truth))
    if len(ids) != count or not np.array_equal(np.sort(ids), np.arange(count)):
        raise ValueError(f"{source}: expected one row per Gaussian 0..{count - 1}, found {len(ids)} rows")
    labels = np.empty(count, dtype=object)
    labels[ids] = truth["part"].astype(str).to_numpy()
    return labels


def _mm(frame: HeadFrame, mm: float) -> float:
    """Millimetres of a typical head in this head's units."""
    return float(mm) * frame.size / HEAD_SIZE_MM


def _surface_normals(placed: pd.DataFrame, rig: Rig | None, frame: HeadFrame) -> tuple[np.ndarray, np.ndarray]:
    """The outward normal at each Gaussian (its bound triangle's at the neutral timestep, oriented away from the
    head's centre; out of the centre for a plain capture) and how much its triangle, as wound, faces away from the
    chart's axis (-1..1): the inside of the mouth and of the cheeks faces in."""
    points = placed[gt.POSITION].to_numpy(np.float64)
    out = points - frame.centre
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)
    if rig is None or gt.BINDING not in placed.columns:
        return out, np.ones(len(points))
    v = rig.vertices_at(rig.neutral_timestep).astype(np.float64)[rig.faces[placed[gt.BINDING].to_numpy().astype(np.int64)]]
    normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-18)
    bad = ~np.isfinite(normal).all(axis=1) | (np.linalg.norm(normal, axis=1) < 0.5)
    normal[bad] = out[bad]
    away = outward(points, frame)
    facing = np.einsum("ij,ij->i", normal, away)
    if np.median(facing) < 0:  # a mesh wound the other way round
        facing = -facing
    flip = np.einsum("ij,ij->i", normal, out) < 0
    normal[flip] *= -1
    return normal, facing


def _tangent_frames(normal: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Rotations whose columns are (``direction`` in the tangent plane, normal x it, ``normal``)."""
    g = direction - np.einsum("ij,ij->i", direction, normal)[:, None] * normal
    weak = np.linalg.norm(g, axis=1) < 1e-6
    if weak.any():  # the direction is along the normal: any tangent will do
        helper = np.where(np.abs(normal[weak, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        g[weak] = np.cross(normal[weak], helper)
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    return np.stack([g, np.cross(normal, g), normal], axis=2)


def _growth(style: Style, uv: np.ndarray, frame: HeadFrame) -> np.ndarray:
    """The direction hair grows in, per Gaussian (world space, before projection onto the skin)."""
    outward = np.sign(uv[:, :1]) * frame.left[None]
    down = -np.broadcast_to(frame.up, outward.shape)
    if style.growth == "mustache":
        return down + 0.6 * outward
    if style.growth == "brow":
        return outward + 0.35 * frame.up[None]
    return down.copy()


def _set_rotation(placed: pd.DataFrame, rows: np.ndarray, frames: np.ndarray) -> None:
    placed.loc[rows, gt.ROTATION] = Rotation.from_matrix(frames).as_quat(scalar_first=True).astype(np.float32)


def _clear(
    placed: pd.DataFrame, rows: np.ndarray, skin: np.ndarray, normal: np.ndarray, rig: Rig | None, frame: HeadFrame
) -> None:
    """Cleared Gaussians lie flat on their own triangle, with the colour and opacity of the skin around them."""
    if not len(rows):
        return
    points = placed[gt.POSITION].to_numpy(np.float64)
    target = points[rows]
    if rig is not None and gt.BINDING in placed.columns:
        triangles = rig.vertices_at(rig.neutral_timestep).astype(np.float64)[
            rig.faces[placed[gt.BINDING].to_numpy().astype(np.int64)[rows]]
        ]
        target = trimesh.triangles.closest_point(triangles, target)
    target = target + normal[rows] * _mm(frame, _FLAT_MM)
    donors = np.flatnonzero(skin)
    if not len(donors):
        raise ValueError(f"{placed.attrs.get(gt.ATTR_AVATAR, 'avatar')}: no skin Gaussians to take a cleared part's colour from")
    _, near = cKDTree(points[donors]).query(target, k=min(_SKIN_NEIGHBOURS, len(donors)))
    near = donors[np.asarray(near).reshape(len(rows), -1)]
    f_dc = placed[gt.F_DC].to_numpy(np.float64)
    # the skin around a shaved beard is the lighter of its neighbours (stray dark strands and shadows are not skin)
    luma = f_dc[near] @ np.array([0.299, 0.587, 0.114])
    light = np.argsort(luma, axis=1)[:, luma.shape[1] // 2 :]
    near = np.take_along_axis(near, light, axis=1)
    placed.loc[rows, gt.F_DC] = np.median(f_dc[near], axis=1).astype(np.float32)
    placed.loc[rows, gt.OPACITY] = np.median(placed[gt.OPACITY].to_numpy(np.float64)[near], axis=1).astype(np.float32)
    spread = np.median(placed[gt.SCALE].to_numpy(np.float64)[near].max(axis=2), axis=1)
    placed.loc[rows, gt.SCALE] = np.stack([spread, spread, np.full(len(rows), np.log(_mm(frame, _FLAT_MM)))], axis=1).astype(
        np.float32
    )
    placed.loc[rows, gt.POSITION] = target.astype(np.float32)
    _set_rotation(placed, rows, _tangent_frames(normal[rows], np.broadcast_to(frame.up, (len(rows), 3)).copy()))


def _gaps(placed: pd.DataFrame, rig: Rig | None) -> np.ndarray:
    """How far each Gaussian lies from its own triangle at the neutral timestep (0 for a plain capture)."""
    if rig is None or gt.BINDING not in placed.columns:
        return np.zeros(len(placed))
    points = placed[gt.POSITION].to_numpy(np.float64)
    binding = placed[gt.BINDING].to_numpy().astype(np.int64)
    triangles = rig.vertices_at(rig.neutral_timestep).astype(np.float64)[rig.faces[binding]]
    return np.linalg.norm(trimesh.triangles.closest_point(triangles, points) - points, axis=1)


def _loose_near(placed: pd.DataFrame, gap: np.ndarray, labels: np.ndarray, hair: np.ndarray, frame: HeadFrame) -> np.ndarray:
    """Skin Gaussians that stand off their triangle close to the hair: the translucent blur LAM draws round a
    hairline, which would float round a bald head as a ghost of the hair."""
    points = placed[gt.POSITION].to_numpy(np.float64)
    loose = (labels == SKIN) & (gap > _mm(frame, _LOOSE_MM))
    if not loose.any():
        return loose
    distance, _ = cKDTree(points[hair]).query(points[loose])
    out = np.zeros(len(points), dtype=bool)
    out[np.flatnonzero(loose)[distance < _mm(frame, _NEAR_HAIR_MM)]] = True
    return out


def _hair_colours(style: Style, colour: str, count: int, skin_rgb: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Per-strand RGB: the colour with strand-to-strand variation, dark strands among grey, skin through stubble."""
    base = np.asarray(COLOURS[colour], dtype=np.float64)
    rgb = base[None] * np.exp(rng.normal(0.0, 0.18, (count, 1))) + rng.normal(0.0, 0.012, (count, 3))
    dark = rng.random(count) < DARK_STRANDS.get(colour, 0.0)
    rgb[dark] = np.asarray(COLOURS["black"]) * 3.0
    if style.skin_mix > 0:
        rgb = (1 - style.skin_mix) * rgb + style.skin_mix * skin_rgb
    return np.clip(rgb, 0.0, 1.0)


def grow_style(
    table: pd.DataFrame,
    rig: Rig | None,
    truth: pd.DataFrame,
    landmarks: np.ndarray,
    style: Style,
    colour: str,
    seed: np.random.SeedSequence | int,
    frozen: np.ndarray | None = None,
) -> GrownHead:
    """One variant of a head: ``style`` in ``colour`` grown where the face's ``landmarks`` (478 MediaPipe points on
    the neutral head, world space) place it; the same inputs and seed give the same variant. ``frozen`` Gaussians
    (another style's hair) are neither cleared nor grown on."""
    rng = np.random.default_rng(seed)
    n = len(table)
    labels = truth_labels(truth, n)
    frame = head_frame(rig if gt.BINDING in table.columns else None, table)
    rigged = gt.BINDING in table.columns and rig is not None
    placed = globalize(table, rig, rig.neutral_timestep) if rigged else table.copy()
    points = placed[gt.POSITION].to_numpy(np.float64)
    uv, rho = chart(points, frame), radial(points, frame)
    landmarks_uv = chart(symmetric_outline(landmarks, frame), frame)
    normal, facing = _surface_normals(placed, rig if rigged else None, frame)
    # every random draw happens here, in a fixed order and size, whatever the style does with it
    coin, edge_noise = rng.random(n), rng.normal(0.0, 1.0, n)
    standoff, length, angle = rng.uniform(0.6, 1.4, n), rng.uniform(0.7, 1.3, n), rng.normal(0.0, 0.3, n)
    opacity = rng.uniform(*style.opacity, n)

    frozen = np.zeros(n, dtype=bool) if frozen is None else np.asarray(frozen, dtype=bool)
    cleared = np.isin(labels, style.clears) & ~frozen
    if style.kind == "bald" and rigged and cleared.any():
        cleared |= _loose_near(placed, _gaps(placed, rig), labels, cleared, frame)
    hair = np.full(n, "", dtype=object)
    allowed = np.isin(labels, (*style.allowed, *style.clears)) & ~frozen
    # hair grows on the skin one sees: facing out of the head, and in front in some view (not the inside of the
    # mouth, nor what LAM hides behind its translucent skin)
    eligible = outer_layer(uv, rho, allowed & (facing > _MIN_FACING) & seen_gaussians(placed, frame))
    for part, polygons in zip(style.parts, style.regions, strict=False):
        distance = region_distance(uv, polygons, style.holes, landmarks_uv)
        p = edge_probability(distance, style.softness, edge_noise * style.edge_noise) * style.density
        take = eligible & (hair == "") & (coin < p)
        if part.startswith("left_"):
            take &= uv[:, 0] >= 0
        elif part.startswith("right_"):
            take &= uv[:, 0] < 0
        hair[take] = part
    grown = hair != ""
    out = labels.copy()
    skin = (labels == SKIN) & ~grown & ~cleared
    clear_rows = np.flatnonzero(cleared & ~grown)
    _clear(placed, clear_rows, skin, normal, rig if rigged else None, frame)
    out[clear_rows] = SKIN

    rows = np.flatnonzero(grown)
    if len(rows):
        skin_rgb = gt.rgb_from_dc(placed[gt.F_DC].to_numpy(np.float64)[rows])
        rgb = _hair_colours(style, colour, len(rows), skin_rgb, rng)
        placed.loc[rows, gt.F_DC] = gt.dc_from_rgb(rgb).astype(np.float32)
        placed.loc[rows, gt.OPACITY] = np.log(opacity[rows] / (1 - opacity[rows])).astype(np.float32)
        lift = normal[rows] * (_mm(frame, style.standoff_mm) * standoff[rows])[:, None]
        placed.loc[rows, gt.POSITION] = (points[rows] + lift).astype(np.float32)
        direction = _growth(style, uv[rows], frame)
        frames = _tangent_frames(normal[rows], direction)
        turn = Rotation.from_rotvec(normal[rows] * angle[rows, None])  # strands are not all parallel
        g = turn.apply(frames[:, :, 0])
        frames = _tangent_frames(normal[rows], g)
        _set_rotation(placed, rows, frames)
        # where the head's Gaussians are sparse (LAM's neck, brows) a strand grows to cover the gap to its neighbours
        spacing = cKDTree(points[eligible]).query(points[rows], k=min(4, int(eligible.sum())))[0]
        spacing = np.atleast_2d(spacing)[:, 1:].mean(axis=1) if spacing.ndim == 2 and spacing.shape[1] > 1 else 0.0
        spacing = np.minimum(spacing, _mm(frame, _MAX_GAP_MM))  # a lone Gaussian does not become a smear
        sigma = np.stack(
            [
                np.maximum(_mm(frame, style.length_mm) / _STRAND_SIGMAS, style.cover[0] * spacing) * length[rows],
                np.maximum(_mm(frame, style.width_mm) / _STRAND_SIGMAS, style.cover[1] * spacing),
                np.full(len(rows), _mm(frame, _FLAT_MM)),
            ],
            axis=1,
        )
        placed.loc[rows, gt.SCALE] = np.log(sigma).astype(np.float32)
        out[rows] = hair[rows]
    changed_rows = np.union1d(clear_rows, rows)
    rest = gt.rest_columns(gt.sh_degree_of(table))
    if rest and len(changed_rows):
        placed.loc[changed_rows, rest] = np.float32(0.0)  # a changed Gaussian's colour is its own, seen from anywhere
    result = localize(placed, rig, rig.neutral_timestep) if rigged else placed
    columns = gt.table_columns(gt.sh_degree_of(table), gt.BINDING in table.columns)
    values = {c: table[c].to_numpy().copy() for c in columns}  # unchanged Gaussians keep their stored bits exactly
    for c in columns:
        values[c][changed_rows] = result[c].to_numpy()[changed_rows]
    result = gt.make_table(
        values,
        avatar_id=str(table.attrs.get(gt.ATTR_AVATAR, "")),
        sh_degree=gt.sh_degree_of(table),
        source_sha256=str(table.attrs.get(gt.ATTR_CHECKSUM, "")),
        source_file=str(table.attrs.get(gt.ATTR_SOURCE, "")),
        frame=str(table.attrs.get(gt.ATTR_FRAME, "local")),
    )
    changed = np.zeros(n, dtype=bool)
    changed[changed_rows] = True
    counts = {str(k): int(v) for k, v in pd.Series(out[changed], dtype=object).value_counts().sort_index().items()}
    truth_out = pd.DataFrame({"gaussian": np.arange(n, dtype=np.int32), "part": out.astype(str)})
    return GrownHead(result, truth_out, changed, counts)


def grow_styles(
    table: pd.DataFrame,
    rig: Rig | None,
    truth: pd.DataFrame,
    landmarks: np.ndarray,
    styles: Sequence[Style],
    colour: str,
    seeds: Sequence[np.random.SeedSequence | int],
) -> GrownHead:
    """Several styles on one head, each in turn: a style clears and grows on what the earlier ones left, never on
    their hair (where two overlap the first keeps its hair). One style is :func:`grow_style`."""
    step = grow_style(table, rig, truth, landmarks, styles[0], colour, seeds[0])
    changed = step.changed.copy()
    for style, seed in zip(styles[1:], seeds[1:], strict=True):
        hair = changed & (step.truth["part"].to_numpy() != SKIN)
        step = grow_style(step.table, rig, step.truth, landmarks, style, colour, seed, frozen=hair)
        changed |= step.changed
    labels = step.truth["part"].to_numpy()
    counts = {str(k): int(v) for k, v in pd.Series(labels[changed], dtype=object).value_counts().sort_index().items()}
    return GrownHead(step.table, step.truth, changed, counts)
