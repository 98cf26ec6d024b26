"""Regions for every avatar: the rig's own regions where it has them, MediaPipe landmark regions elsewhere.

:func:`find_regions` renders the neutral head from a few framed views, finds MediaPipe's landmarks,
lifts them onto the mesh (or, for a plain capture, onto its Gaussians) and grows the region
vocabulary (docs/architecture.md, "Real heads, cameras, regions") over the surface. Regions the rig
already has (demo heads, FLAME masks) keep priority, renamed through :data:`RIG_REGION_MAP`: a region
the rig has is taken whole from the rig, and the landmarks fill the regions it lacks (faces the
landmarks put in a region the rig has become ``skin``).
The result converts to a parquet-friendly table and back, and to a :class:`Rig` whose ``regions``
hold the found regions, so the segment catalog and the swap stage use them unchanged.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.regions.grow import (
    PRIORITY,
    GrowRules,
    face_frame,
    grow_regions,
    pieces_by_position,
)
from faceparts_pipeline.regions.landmarks import (
    DEFAULT_DISTANCE,
    DEFAULT_SIZE,
    FaceLandmarker,
    LandmarkView,
    detect_landmarks,
    region_cameras,
    render_neutral,
)
from faceparts_pipeline.regions.lift import (
    LiftedLandmarks,
    Surface,
    appearance,
    camera_rays,
    gaussian_surface,
    lift_landmarks,
    mesh_surface,
)
from faceparts_pipeline.regions.vocabulary import REGIONS
from faceparts_pipeline.render.framing import head_frame
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)

# A rig's own region names -> the vocabulary. The demo head already speaks it; FLAME_masks.pkl names
# the eyeballs "left/right_eyeball" and has regions too broad or too vague to name a part ("face",
# "eye_region", "left/right_eye_region", "boundary"): those, GaussianAvatars' "teeth" and any name not
# listed here are left for the landmarks to fill.
RIG_REGION_MAP: dict[str, str | None] = {
    **{name: name for name in REGIONS},
    "left_eyeball": "left_eye",
    "right_eyeball": "right_eye",
    "face": None,
    "eye_region": None,
    "left_eye_region": None,
    "right_eye_region": None,
    "boundary": None,
    "teeth": None,
}
ORIGIN_RIG, ORIGIN_LANDMARKS = "rig", "landmarks"


@dataclass(frozen=True)
class RegionResult:
    """A region per element (mesh face of a rig, or Gaussian of a plain capture) and where it came from."""

    kind: str  # "face" or "gaussian"
    labels: np.ndarray  # (N,) region names, the rig's regions first
    origin: np.ndarray  # (N,) "rig" or "landmarks"
    landmark_labels: np.ndarray  # (N,) what the landmarks alone say
    landmarks: LiftedLandmarks | None = None
    views: tuple[str, ...] = ()  # the views MediaPipe found the face in
    model: str = ""
    # rigged avatars: Gaussians far from their bound face (LAM's hair and shoulders) labelled by where they are
    detached: np.ndarray | None = None  # (G,) bool
    detached_labels: np.ndarray | None = None  # (G,) region of each Gaussian's own position ("" where attached)
    # rigged avatars with separate eyeballs: Gaussians of a landmark eye's eyeball that draw the lid (``lid_gaussians``)
    through_lids: np.ndarray | None = None  # (G,) bool
    # rigged avatars (GrowRules.brow_by_position): the brow each Gaussian's own position is in, where its landmark-labelled
    # face is skin, forehead or brow ("" elsewhere): LAM's faces at the brows are large and sparse
    brows_by_position: np.ndarray | None = None  # (G,) region names

    def faces_of(self, region: str) -> np.ndarray:
        """Element ids of one region."""
        return np.flatnonzero(self.labels == region)


def rig_labels(rig: Rig, region_map: Mapping[str, str | None] | None = None, left: np.ndarray | None = None) -> np.ndarray:
    """The rig's own regions as vocabulary names per face ("" where it has none), mapped by ``region_map``.

    Where two mapped regions share a face the later one in the landmark priority wins. Given the
    avatar's ``left`` axis, a left/right pair lying on the wrong sides is swapped (and logged).
    """
    region_map = RIG_REGION_MAP if region_map is None else region_map
    by_name: dict[str, list[np.ndarray]] = {}
    for name, faces in rig.regions.items():
        target = region_map.get(name)
        if target:
            by_name.setdefault(target, []).append(np.asarray(faces, dtype=np.int64))
    if left is not None:
        centres = rig.vertices_at(rig.neutral_timestep)[rig.faces].mean(axis=1) @ np.asarray(left, dtype=np.float64)
        for part in ("eye", "brow", "cheek", "ear"):
            a, b = f"left_{part}", f"right_{part}"
            if a in by_name and b in by_name:
                if np.mean(centres[np.concatenate(by_name[a])]) < np.mean(centres[np.concatenate(by_name[b])]):
                    log.warning("regions: the rig's %s lies right of its %s: swapped", a, b)
                    by_name[a], by_name[b] = by_name[b], by_name[a]
    labels = np.full(rig.num_faces, "", dtype=object)
    for name in PRIORITY:
        for faces in by_name.get(name, []):
            labels[faces] = name
    return labels


def _placement(table: pd.DataFrame, rig: Rig, surface: Surface, detach: float) -> tuple[pd.DataFrame, np.ndarray]:
    """The neutral global Gaussians, and which lie farther than ``detach`` head sizes from their bound face."""
    placed = globalize(table, rig, rig.neutral_timestep)
    binding = table[gt.BINDING].to_numpy().astype(np.int64)
    gap = np.linalg.norm(placed[gt.POSITION].to_numpy(np.float64) - surface.points[binding], axis=1)
    return placed, gap > detach * surface.frame.size


def labels_of(face_labels: np.ndarray, table: pd.DataFrame) -> np.ndarray:
    """Per-Gaussian labels of a rigged avatar from per-face ones (through ``binding``)."""
    return face_labels[table[gt.BINDING].to_numpy().astype(np.int64)]


def face_colours(table: pd.DataFrame, num_faces: int, attached: np.ndarray) -> np.ndarray:
    """Each face's own colour: the opacity-weighted mean base colour of the Gaussians bound to it and lying on it
    (NaN where none), so hair drawn over a neighbouring face does not colour that face."""
    binding = table[gt.BINDING].to_numpy().astype(np.int64)[attached]
    rgb = np.clip(gt.rgb_from_dc(table[gt.F_DC].to_numpy(np.float64)[attached]), 0, 1)
    weight = gt.opacity_of(table)[attached]
    total = np.bincount(binding, weight, minlength=num_faces)
    colours = np.stack([np.bincount(binding, weight * rgb[:, c], minlength=num_faces) for c in range(3)], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total[:, None] > 0, colours / total[:, None], np.nan)


def _surface_and_pieces(table: pd.DataFrame, rig: Rig | None) -> tuple[Surface, np.ndarray | None]:
    frame = head_frame(rig if gt.BINDING in table.columns else None, table)
    if gt.BINDING in table.columns:
        if rig is None:
            raise AvatarInputError(
                table.attrs.get(gt.ATTR_SOURCE) or None, "binding_0", "a rigged avatar needs its rig for regions"
            )
        return mesh_surface(rig, frame), pieces_by_position(rig.faces, rig.vertices_at(rig.neutral_timestep))
    return gaussian_surface(table, frame), None


def find_regions(
    table: pd.DataFrame,
    rig: Rig | None,
    models: FaceLandmarker | None = None,
    views: Mapping[str, Sequence[float]] | None = None,
    size: int = DEFAULT_SIZE,
    distance: float = DEFAULT_DISTANCE,
    rules: GrowRules | None = None,
    region_map: Mapping[str, str | None] | None = None,
    use_rig_regions: bool = True,
    detach: float = 0.1,
) -> RegionResult:
    """Regions of one avatar: per face for a rigged avatar (``table`` bound to ``rig``), per Gaussian for a plain capture.

    ``models`` is a :class:`FaceLandmarker` to reuse across avatars (one is opened and closed here if
    None); ``use_rig_regions=False`` ignores the rig's own regions (to score the landmarks against them).
    Gaussians of a rigged avatar farther than ``detach`` head sizes from their bound face also get the
    region of their own position (``detached_labels``), since their face's region may not describe them.
    """
    surface, pieces = _surface_and_pieces(table, rig)
    cameras = region_cameras(surface.frame, views, size, distance)
    images = render_neutral(table, rig if surface.kind == "face" else None, cameras)
    landmarker = models or FaceLandmarker()
    try:
        found: list[LandmarkView] = detect_landmarks(images, cameras, landmarker)
        model = landmarker.name
    finally:
        if models is None:
            landmarker.close()
    lifted, far, far_labels, placed = None, None, None, None
    cams, pictures = list(cameras.values()), list(images.values())
    if found:
        lifted = lift_landmarks(surface, found)
        colours, seen = appearance(surface, cams, pictures)
        if surface.kind == "face":
            placed, far = _placement(table, rig, surface, detach)
            own = face_colours(table, len(surface), ~far)
            colours = np.where(np.isfinite(own) & seen[:, None], own, colours)
        grown = grow_regions(surface, lifted, seen, pieces, rules, colours)
        if surface.kind == "face":
            gaussians = gaussian_surface(placed, surface.frame)
            g_colours, g_seen = appearance(gaussians, cams, pictures)
            by_position = grow_regions(gaussians, lifted, g_seen, None, rules, g_colours)
    else:
        log.warning(
            "regions: MediaPipe found no face in any view of %s: every element is 'skin'", table.attrs.get(gt.ATTR_AVATAR)
        )
        grown = np.full(len(surface), "skin", dtype=object)
    labels, origin = grown.copy(), np.full(len(surface), ORIGIN_LANDMARKS, dtype=object)
    if surface.kind == "face" and use_rig_regions and rig.regions:
        left = face_frame(lifted, surface.frame.up).left if lifted is not None else surface.frame.left
        own = rig_labels(rig, region_map, left)
        has = own != ""
        # a region the rig has is taken whole from the rig (isin on the few distinct names: on object arrays of
        # every face it compared name by name, ~1 min for a 100k head)
        labels[~has & np.isin(labels, np.unique(own[has].astype(str)))] = "skin"
        labels[has], origin[has] = own[has], ORIGIN_RIG
    through = None
    rules_used = rules or GrowRules()
    if surface.kind == "face" and pieces is not None and lifted is not None and rules_used.lid_min_opacity > 0:
        eyes = np.isin(labels, ["left_eye", "right_eye"]) & (origin == ORIGIN_LANDMARKS)
        through = lid_gaussians(table, placed, surface, pieces, eyes, cams, rules_used.lid_min_opacity)
    if far is not None:
        far_labels = np.full(len(table), "", dtype=object)
        if far.any():
            far_labels[far] = by_position[far]
            # hair hangs from the scalp: a far Gaussian of a scalp face stays scalp unless it is down on the body
            far_labels[far & (labels_of(labels, table) == "scalp") & (far_labels != "clothing")] = "scalp"
    brows = None
    if far is not None and rules_used.brow_by_position > 0:
        brows = brows_by_position(labels_of(labels, table), labels_of(origin, table), by_position, far)
    counts = {name: int((labels == name).sum()) for name in REGIONS if (labels == name).any()}
    log.info(
        "regions of %s (%s, views %s): %s", table.attrs.get(gt.ATTR_AVATAR, "?"), surface.kind, [v.name for v in found], counts
    )
    names = tuple(v.name for v in found)
    if through is not None:
        log.info("regions: %d eyeball Gaussians hidden behind the lids yet opaque enough to draw them: skin", through.sum())
    if brows is not None:
        log.info("regions: %d Gaussians lie in a brow by their own position: brow", int((brows != "").sum()))
    return RegionResult(surface.kind, labels, origin, grown, lifted, names, model, far, far_labels, through, brows)


BROWS = ("left_brow", "right_brow")


def brows_by_position(face_label: np.ndarray, face_origin: np.ndarray, own: np.ndarray, far: np.ndarray) -> np.ndarray:
    """The brow each Gaussian's own position lies in (``own``: its region by position), for the Gaussians attached to
    a landmark-labelled skin, forehead or brow face (``face_label`` / ``face_origin`` of its bound face); "" elsewhere.

    On LAM heads a vertex carries one Gaussian and the mesh is sparse at the brows, so a face there spans a brow's edge
    and the skin beside it: by face, a brow's tail and lower edge are skin. A rig's own regions are left alone.
    """
    mine = np.isin(own, BROWS) & ~np.asarray(far, dtype=bool) & (np.asarray(face_origin) == ORIGIN_LANDMARKS)
    mine &= np.isin(face_label, ["skin", "forehead", *BROWS])
    return np.where(mine, own, "").astype(object)


def lid_gaussians(
    table: pd.DataFrame,
    placed: pd.DataFrame,
    surface: Surface,
    pieces: np.ndarray,
    eye_faces: np.ndarray,
    cameras: Sequence,
    min_opacity: float,
) -> np.ndarray:
    """Gaussians bound to ``eye_faces`` of a separate mesh piece (an eyeball) that every camera sees behind the
    head's main piece (the lids), yet with opacity above ``min_opacity``: on LAM heads they draw the lids' shading
    through translucent lid Gaussians (leaving them out lightens the lids visibly), so they look like skin."""
    import trimesh  # noqa: PLC0415

    binding = table[gt.BINDING].to_numpy().astype(np.int64)
    main = np.bincount(pieces).argmax()
    opacity = gt.opacity_of(table)
    ids = np.flatnonzero(eye_faces[binding] & (pieces[binding] != main) & (opacity > min_opacity))
    out = np.zeros(len(table), dtype=bool)
    if not len(ids):
        return out
    lids = trimesh.Trimesh(surface.mesh.vertices, surface.mesh.faces[pieces == main], process=False, validate=False)
    points = placed[gt.POSITION].to_numpy(np.float64)[ids]
    hidden = np.ones(len(ids), dtype=bool)
    for camera in cameras:
        origins, directions = camera_rays(camera, camera.project(points)[0])
        locations, rays, _ = lids.ray.intersects_location(origins, directions, multiple_hits=False)
        hit = np.full(len(ids), np.inf)
        hit[rays] = np.linalg.norm(locations - origins[rays], axis=1)
        hidden &= np.linalg.norm(points - camera.position, axis=1) > hit
    out[ids[hidden]] = True
    return out


def gaussian_regions(table: pd.DataFrame, result: RegionResult, by_position: bool = False) -> np.ndarray:
    """The region of each Gaussian: its bound face's for a rigged avatar (``by_position``: where it lies, for
    the Gaussians far from their face), its own for a plain capture."""
    if result.kind != "face":
        return result.labels
    labels = result.labels[table[gt.BINDING].to_numpy().astype(np.int64)]
    if by_position and result.detached is not None:
        labels = labels.copy()
        labels[result.detached] = result.detached_labels[result.detached]
    if by_position and result.brows_by_position is not None:
        labels = labels.copy()
        mine = result.brows_by_position != ""
        labels[mine] = result.brows_by_position[mine]
    if by_position and result.through_lids is not None:
        labels = labels.copy()
        labels[result.through_lids] = "skin"
    return labels


def rig_with_regions(rig: Rig, labels: np.ndarray | RegionResult) -> Rig:
    """The rig with the found regions (face ids per vocabulary name); its other regions are kept, listed first."""
    labels = labels.labels if isinstance(labels, RegionResult) else np.asarray(labels, dtype=object)
    if len(labels) != rig.num_faces:
        raise ValueError(f"region labels: expected one per rig face ({rig.num_faces}), found {len(labels)}")
    others = {name: faces for name, faces in rig.regions.items() if name not in REGIONS}
    found = {name: np.flatnonzero(labels == name).astype(np.int64) for name in REGIONS if (labels == name).any()}
    return replace(rig, regions={**others, **found})


def regions_table(result: RegionResult) -> pd.DataFrame:
    """The result as a table: ``face`` (or ``gaussian``), ``region``, ``origin``, ``landmark_region``."""
    categories = pd.CategoricalDtype(list(REGIONS))
    return pd.DataFrame(
        {
            result.kind: np.arange(len(result.labels), dtype=np.int64),
            "region": pd.Categorical(result.labels, dtype=categories),
            "origin": pd.Categorical(result.origin, categories=[ORIGIN_RIG, ORIGIN_LANDMARKS]),
            "landmark_region": pd.Categorical(result.landmark_labels, dtype=categories),
        }
    )


def result_from_table(table: pd.DataFrame, source: str | Path | None = None) -> RegionResult:
    """Inverse of :func:`regions_table` (the lifted landmarks are not kept); bad tables raise naming the column."""
    kind = next((k for k in ("face", "gaussian") if k in table.columns), None)
    if kind is None:
        raise AvatarInputError(source, "face", f"expected a 'face' or 'gaussian' id column, found {list(table.columns)}")
    ids = table[kind].to_numpy()
    if not np.array_equal(ids, np.arange(len(table))):
        raise AvatarInputError(source, kind, "expected ids 0..N-1 in order, one row per element")
    columns = {}
    for column, allowed in (("region", REGIONS), ("origin", (ORIGIN_RIG, ORIGIN_LANDMARKS)), ("landmark_region", REGIONS)):
        if column not in table.columns:
            raise AvatarInputError(source, column, f"missing column (expected one of {list(allowed)} per row)")
        values = table[column].astype(object).to_numpy()
        bad = ~np.isin(values, allowed)
        if bad.any():
            raise AvatarInputError(
                source, column, f"expected one of {list(allowed)}, found {values[bad][0]!r} at row {np.argmax(bad)}"
            )
        columns[column] = values
    return RegionResult(kind, columns["region"], columns["origin"], columns["landmark_region"])


def region_iou(
    found: np.ndarray, truth: np.ndarray, weights: np.ndarray | None = None, names: Sequence[str] | None = None
) -> dict[str, float]:
    """Intersection over union of each region between two labellings of the same elements (optionally area-weighted).

    Regions absent from both labellings are left out; ``names`` picks which to score (default: every
    name present in either).
    """
    found, truth = np.asarray(found, dtype=object), np.asarray(truth, dtype=object)
    if found.shape != truth.shape:
        raise ValueError(f"region_iou: expected labellings of one size, found {found.shape} and {truth.shape}")
    w = np.ones(len(found)) if weights is None else np.asarray(weights, dtype=np.float64)
    names = names if names is not None else [n for n in REGIONS if (found == n).any() or (truth == n).any()]
    scores = {}
    for name in names:
        a, b = found == name, truth == name
        union = w[a | b].sum()
        if union > 0:
            scores[name] = float(w[a & b].sum() / union)
    return scores


def face_areas(rig: Rig) -> np.ndarray:
    """Area of every face of the rig's neutral mesh (to weight an IoU by surface)."""
    v = np.asarray(rig.vertices_at(rig.neutral_timestep), dtype=np.float64)[rig.faces]
    return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
