"""Grow named regions over a head's surface from its lifted MediaPipe landmarks.

Everything is measured in a face frame built from the landmarks themselves, so placement, scale
and units do not matter: the origin is between the eyes, ``left`` runs from the right eye to the
left eye (the avatar's own left), ``up`` is the head frame's up, ``front = left x up``, and lengths
are in inter-ocular distances (IOD, eye centre to eye centre). Heights of the brows, eyes, nose,
mouth corners and chin come from MediaPipe's index sets; an azimuth around a vertical axis through
the ears (the face oval's outermost points) carries the rules round to the back of the head.

- polygons (landmark outlines in the front plane, on elements some view sees): eyes (eye contour;
  on a mesh whose eyeballs are separate pieces, the whole piece the iris landmarks hit), brows
  (lower + upper brow line), lips (outer lip contour; hidden elements inside it, the mouth's
  inside, go with the lips), nose (hull of MediaPipe's nose set);
- bands between landmark heights: mustache zone (from a share of the way down the upper lip, nose base to
  mouth corners, to the upper lip's outline, as wide as the mouth),
  beard zone (below a line from the mouth corners up to the sideburns, in front of the ears, above
  the neck), cheeks, forehead;
- round the head: scalp (above a hairline through the top of the face oval in front, brow height at
  the sides and mouth height at the back), ears (at the sides between nose and brow height, at and
  behind the face oval's outermost points), neck (below the chin), clothing (below the neck, where the
  body widens into shoulders); ``skin`` is the rest.

A later rule overrides an earlier one in :data:`PRIORITY` (as the demo head's regions do).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from matplotlib.path import Path as PolygonPath
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from faceparts_pipeline.parameters import code_only, setting
from faceparts_pipeline.regions.landmarks import landmark_indices, landmark_sets
from faceparts_pipeline.regions.lift import LiftedLandmarks, Surface
from faceparts_pipeline.regions.vocabulary import REGION_ORDER

# assignment order: a later region takes an element from an earlier one (the demo heads' own order)
PRIORITY = list(REGION_ORDER)


@dataclass(frozen=True)
class GrowRules:
    """Margins and slopes of the region rules, in inter-ocular distances (IOD) unless named otherwise."""

    forehead_above_brow: float = code_only(0.0)  # the forehead starts this far above the brows' top
    face_azimuth: float = code_only(75.0)  # degrees: the face's front (forehead, cheeks) ends here
    cheek_below_eye: float = code_only(0.15)  # cheeks start this far below the lower eyelid ...
    cheek_beside_nose: float = code_only(0.05)  # ... and this far beside the nose's widest point
    beard_below_corner: float = code_only(0.12)  # the beard line starts this far below the mouth corners ...
    beard_beside_corner: float = code_only(0.1)  # ... this far outside them ...
    beard_slope: float = code_only(0.75)  # ... rises this steeply towards the ears ...
    beard_cap_above_nose_tip: float = code_only(0.1)  # ... up to this far above the nose tip
    beard_behind_ear: float = code_only(0.0)  # the beard zone ends this far behind the ears' centre
    mustache_beside_corner: float = code_only(0.05)  # the mustache zone is as wide as the mouth plus this, ...
    # ... from this share of the way down from the nose's base to the mouth corners (a share of the face's own upper
    # lip, not of the eye distance: eye spacing says nothing about where a nose ends) ...
    mustache_below_nose_share: float = setting(0.22, ge=0)
    mustache_height: float = code_only(0.2)  # ... down to the upper lip, or this far below the nose where the lip is higher
    brow_grow: float = setting(0.12, ge=0)  # the brow outline grows by this much all round
    brow_thickness: float = code_only(0.17)  # a brow reaches at most this far below its upper edge
    brow_zone_grow: float = setting(0.12, ge=0)  # with colours: the zone a brow's dark hair is looked for in ...
    brow_darker: float = code_only(0.3)  # ... hair darker than the skin by this share ...
    brow_min_dark: float = code_only(0.3)  # ... used when it covers at least this share of the outline's elements ...
    brow_close: float = setting(0.0, ge=0)  # ... with the zone's elements this close to that hair
    # rigged avatars: a Gaussian on a skin / forehead face takes the brow its own position lies in (LAM's faces at the
    # brows are large and sparse, so a brow's tail and lower edge fall on faces labelled skin). 0 = off, 1 = on
    brow_by_position: float = setting(1.0, ge=0)
    # the outer lip contour grows by this much (LAM: corners and lip line lie just outside it)
    lips_grow: float = setting(0.03, ge=0)
    lips_redder: float = code_only(0.15)  # with colours: lips are redder (green / red lower by this share) than the skin ...
    lips_min_light: float = code_only(0.5)  # ... and not as dark as hair (at least this share of the skin's luminance) ...
    lips_close: float = code_only(0.03)  # ... with the outline's elements this close to such colour ...
    lips_min_red: float = code_only(0.3)  # ... where at least this share of the outline has it
    nose_grow: float = code_only(0.1)  # and the nose's
    hairline_back_below_corner: float = code_only(0.15)  # the scalp's back edge, below the mouth corners
    ear_min_azimuth: float = code_only(55.0)  # degrees: ears are on the sides ...
    ear_above_nose_tip: float = code_only(0.1)  # ... from this far above the nose tip ...
    ear_above_eye: float = code_only(0.2)  # ... up to this far above the eyes ...
    ear_back: float = code_only(0.47)  # ... centred this far back from the eyes to the back of the head (a fraction) ...
    ear_half_depth: float = code_only(0.3)  # ... reaching this far forward and back
    neck_below_chin: float = code_only(0.25)  # the neck starts this far below the chin
    shoulder_widening: float = code_only(1.15)  # clothing: slices this much wider than the narrowest neck slice
    # an eye's contour grows by this much (MediaPipe's almond is tighter than the eyeball shows) ...
    eye_grow: float = code_only(0.05)
    eye_depth: float = code_only(0.3)  # ... and unseen elements this far behind it, and within ...
    eyeball_grow: float = code_only(0.12)  # ... this much of it, are the eyeball (meshes whose eyeballs are not separate pieces)
    mouth_depth: float = code_only(0.8)  # unseen elements this far behind the lips are the mouth's inside
    # an eyeball Gaussian hidden behind the lids from every view yet this opaque draws the lid through them
    # (LAM's translucent lids: the eye-socket shading); it goes with the skin. 0 = off (the whole eyeball is the eye)
    lid_min_opacity: float = setting(0.006, ge=0)
    # a separate mesh piece this small (share of all faces) can be an eyeball (FLAME's: 11%)
    eyeball_max_share: float = code_only(0.2)


@dataclass(frozen=True)
class FaceFrame:
    """The landmark face frame: origin between the eyes, unit axes, the IOD and the ear axis."""

    origin: np.ndarray
    left: np.ndarray
    up: np.ndarray
    front: np.ndarray
    iod: float
    ear_axis_front: float  # front coordinate (IOD) of the vertical axis the azimuth turns around (the ears' centre)

    def coordinates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(left, up, front) coordinates of points in IODs."""
        d = (np.asarray(points, dtype=np.float64) - self.origin) / self.iod
        return d @ self.left, d @ self.up, d @ self.front

    def azimuth(self, u: np.ndarray, f: np.ndarray) -> np.ndarray:
        """Degrees around the ear axis: 0 in front, +90 the left side, +-180 the back."""
        return np.degrees(np.arctan2(u, f - self.ear_axis_front))


def _mean(points: np.ndarray, ids: np.ndarray) -> np.ndarray:
    p = points[ids]
    p = p[np.isfinite(p).all(axis=1)]
    if not len(p):
        raise ValueError(f"no landmark of {list(ids)[:4]}... was lifted onto the head")
    return p.mean(axis=0)


def face_frame(lifted: LiftedLandmarks, up: np.ndarray) -> FaceFrame:
    """The face frame of a set of lifted landmarks (the head frame's ``up``)."""
    points = lifted.points
    eyes = {}
    for side in ("left", "right"):
        iris = landmark_indices(f"{side}_iris")
        eyes[side] = _mean(points, iris) if lifted.valid[iris].sum() >= 3 else _mean(points, landmark_indices(f"{side}_eye"))
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    across = eyes["left"] - eyes["right"]
    left = across - up * (across @ up)
    iod = float(np.linalg.norm(left))
    if iod <= 0:
        raise ValueError("the lifted eyes coincide: no face frame")
    left /= iod
    return FaceFrame(0.5 * (eyes["left"] + eyes["right"]), left, up, np.cross(left, up), iod, 0.0)


def _chains(name: str) -> list[np.ndarray]:
    return [np.asarray(c) for c in landmark_sets()[name]]


def _outline(uh: np.ndarray, chains: list[np.ndarray], thickness: float = np.inf) -> np.ndarray:
    """A closed outline of landmark chains: one loop, or two lines joined end to end (a brow's lower and upper
    edge, the lower one raised to at most ``thickness`` below the upper one)."""
    if len(chains) == 1:
        return uh[chains[0]]
    a, b = uh[chains[0]], uh[chains[1]]
    if np.linalg.norm(a[-1] - b[-1]) > np.linalg.norm(a[-1] - b[0]):
        b = b[::-1]
    if len(a) == len(b) and np.isfinite(thickness):
        lower, upper = (a, b) if np.nanmean(a[:, 1]) < np.nanmean(b[:, 1]) else (b, a)
        lower = np.stack([lower[:, 0], np.maximum(lower[:, 1], upper[:, 1] - thickness)], axis=1)
        a, b = lower, upper
    return np.concatenate([a, b[::-1]])


def _inside(outline: np.ndarray, uh: np.ndarray, grow: float = 0.0) -> np.ndarray:
    """Points inside a closed outline, or within ``grow`` of it."""
    outline = outline[np.isfinite(outline).all(axis=1)]
    if len(outline) < 3:
        return np.zeros(len(uh), dtype=bool)
    inside = PolygonPath(outline).contains_points(uh)
    if grow > 0:
        a, b = outline, np.roll(outline, -1, axis=0)
        near = np.flatnonzero(
            ~inside & (np.abs(uh - outline.mean(axis=0)).max(axis=1) < np.abs(outline - outline.mean(axis=0)).max() + grow)
        )
        d = uh[near, None, :] - a[None]
        edge = b - a
        t = np.clip(np.einsum("nkj,kj->nk", d, edge) / np.maximum((edge**2).sum(axis=1), 1e-12), 0, 1)
        gap = np.linalg.norm(d - t[..., None] * edge[None], axis=-1).min(axis=1)
        inside[near[gap <= grow]] = True
    return inside


def outline_of(luh: np.ndarray, name: str) -> np.ndarray:
    """The closed outline of one landmark set (eye contour, brow, ...) from landmark (left, up) coordinates."""
    return _outline(luh, _chains(name))


def inside_outline(outline: np.ndarray, uh: np.ndarray, grow: float = 0.0) -> np.ndarray:
    """Points inside an outline, or within ``grow`` of it."""
    return _inside(outline, uh, grow)


def _hull(points: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull  # noqa: PLC0415

    points = points[np.isfinite(points).all(axis=1)]
    return points[ConvexHull(points).vertices]


def pieces_by_position(faces: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Connected piece of every face (faces sharing a vertex position are joined, so seams do not split)."""
    _, canonical = np.unique(np.round(np.asarray(vertices, dtype=np.float64), 9), axis=0, return_inverse=True)
    f = canonical.reshape(-1)[faces]
    n = int(canonical.max()) + 1
    rows = np.concatenate([f[:, 0], f[:, 1]])
    cols = np.concatenate([f[:, 1], f[:, 2]])
    _, piece = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)), directed=False)
    return piece[f[:, 0]]


def _interp_line(uh: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Height of a landmark line at lateral positions ``at`` (held flat past its ends)."""
    order = np.argsort(uh[:, 0])
    return np.interp(at, uh[order, 0], uh[order, 1])


def _clothing_height(u: np.ndarray, h: np.ndarray, neck_top: float, widening: float, step: float = 0.1) -> float:
    """Where the body widens below the neck into shoulders (``-inf`` if it never does)."""
    below = h < neck_top
    if below.sum() < 20:
        return -np.inf
    edges = np.arange(neck_top, h[below].min() - step, -step)
    widths = []
    for top, bottom in zip(edges[:-1], edges[1:], strict=False):
        band = below & (h <= top) & (h > bottom)
        widths.append(np.subtract(*np.percentile(u[band], [98, 2])) if band.sum() >= 5 else np.nan)
    widths = np.asarray(widths)
    if not np.isfinite(widths).any():
        return -np.inf
    narrowest = int(np.nanargmin(widths))
    wider = np.flatnonzero(widths[narrowest:] > widening * widths[narrowest])
    return float(edges[narrowest + wider[0]]) if len(wider) else -np.inf


@dataclass(frozen=True)
class FaceMeasures:
    """Where the face's features are, in the face frame (IODs): what the region rules are anchored on."""

    frame: FaceFrame
    brow_top: float  # heights above the eyes' centre line
    brow_mid: float
    eye_low: float
    nose_tip: float
    nose_base: float
    oval_top: float
    chin: float
    corner_h: float  # the mouth corners' height ...
    corner_u: float  # ... and half their distance apart
    nose_half: float  # half the nose's width
    ear_centre: float  # front coordinate of the ears' centre
    lips_outer: np.ndarray  # landmark ids of the outer lip contour, in order


def measure_face(lifted: LiftedLandmarks, up: np.ndarray, points: np.ndarray, ear_back: float = 0.47) -> FaceMeasures:
    """The face frame and the heights / widths of brows, eyes, nose, mouth, chin and ears from lifted landmarks.

    The ears' centre is ``ear_back`` of the way from the eyes to the back of the head (measured on
    ``points``, the head's surface, between nose-tip and eye height); the azimuth turns around it.
    """
    frame = face_frame(lifted, up)
    lu, lh, lf = frame.coordinates(lifted.points)
    nose = landmark_indices("nose")
    nose_tip = float(lh[nose][np.nanargmax(lf[nose])])
    _, h, f = frame.coordinates(points)
    band = (h > nose_tip) & (h < 0)
    back = float(np.percentile(f[band], 1)) if band.sum() >= 10 else float(np.min(f))
    frame = replace(frame, ear_axis_front=ear_back * back)

    def heights(name: str) -> np.ndarray:
        values = lh[landmark_indices(name)]
        return values[np.isfinite(values)]

    outer = sorted(_chains("lips"), key=lambda c: -np.ptp(np.nan_to_num(lu[c])))[0]  # the wider loop
    corners = outer[[np.nanargmin(lu[outer]), np.nanargmax(lu[outer])]]
    oval = landmark_indices("face_oval")
    return FaceMeasures(
        frame=frame,
        brow_top=float(max(heights("left_brow").max(), heights("right_brow").max())),
        brow_mid=float(np.mean([heights("left_brow").mean(), heights("right_brow").mean()])),
        eye_low=float(min(heights("left_eye").min(), heights("right_eye").min())),
        nose_tip=nose_tip,
        nose_base=float(np.nanmin(lh[nose])),
        oval_top=float(np.nanmax(lh[oval])),
        chin=float(np.nanmin(lh[oval])),
        corner_h=float(np.mean(lh[corners])),
        corner_u=float(np.mean(np.abs(lu[corners]))),
        nose_half=float(np.nanmax(np.abs(lu[nose]))),
        ear_centre=frame.ear_axis_front,
        lips_outer=np.asarray(outer),
    )


def _eye(
    name: str, lifted: LiftedLandmarks, seen: np.ndarray, contour: np.ndarray, pieces: np.ndarray | None, max_share: float
) -> np.ndarray:
    """An eye: the small separate mesh piece (eyeball) its iris and the ``seen`` part of its contour land on, with the
    ``contour`` itself (else the contour alone)."""
    if pieces is None:
        return contour
    iris = lifted.elements[landmark_indices(name.replace("eye", "iris"))]
    hit = np.concatenate([pieces[iris[iris >= 0]], pieces[seen]])
    sizes = np.bincount(pieces)
    small = hit[sizes[hit] < max_share * len(pieces)]
    # the eyeball and the eye opening round it (LAM draws lids and lashes with the face mesh's Gaussians)
    return (pieces == np.bincount(small).argmax()) | contour if len(small) else contour


def _luminance(colours: np.ndarray | None, where: np.ndarray | None = None) -> np.ndarray | float | None:
    """Rec. 709 luminance per element, or (given ``where``) the median over those elements (None if there are none)."""
    if colours is None:
        return None
    lum = np.asarray(colours, dtype=np.float64) @ np.array([0.2126, 0.7152, 0.0722])
    if where is None:
        return lum
    values = lum[where & np.isfinite(lum)]
    return float(np.median(values)) if len(values) >= 10 else None


def _by_colour(
    outline: np.ndarray,
    zone: np.ndarray,
    coloured: np.ndarray,
    uh: np.ndarray,
    close: float,
    min_share: float,
    reference: np.ndarray | None = None,
) -> np.ndarray:
    """The ``zone``'s elements within ``close`` of a ``coloured`` one (gaps between hairs closed), or the landmark
    ``outline`` where too little of the zone has the colour (``min_share`` of the ``reference`` outline's elements,
    the outline itself by default: a brow outline grown wide must not raise the bar the brow's hair has to meet)."""
    reference = outline if reference is None else reference
    if coloured.sum() < max(min_share * reference.sum(), 3):
        return outline
    from scipy.spatial import cKDTree  # noqa: PLC0415

    gap, _ = cKDTree(uh[coloured]).query(uh[zone], distance_upper_bound=close + 1e-9)
    found = np.zeros_like(zone)
    found[np.flatnonzero(zone)[gap <= close]] = True
    return found


def grow_regions(
    surface: Surface,
    lifted: LiftedLandmarks,
    seen: np.ndarray,
    pieces: np.ndarray | None = None,
    rules: GrowRules | None = None,
    colours: np.ndarray | None = None,
) -> np.ndarray:
    """A region name per surface element from the lifted landmarks; ``seen`` marks elements some view sees.

    Given ``colours`` (what each element looks like, NaN where unseen), a brow is the hair darker than
    the skin inside a generous brow zone, where the zone holds enough of it (else the landmark outline).
    """
    rules = rules or GrowRules()
    m = measure_face(lifted, surface.frame.up, surface.points, rules.ear_back)
    lu, lh, lf = m.frame.coordinates(lifted.points)
    luh = np.stack([lu, lh], axis=1)
    u, h, f = m.frame.coordinates(surface.points)
    uh = np.stack([u, h], axis=1)
    azimuth = m.frame.azimuth(u, f)
    side = np.abs(azimuth)
    front_half = side < 90
    label = np.full(len(surface), "skin", dtype=object)

    def put(name: str, mask: np.ndarray) -> None:
        label[mask] = name

    face = side < rules.face_azimuth
    put("forehead", face & (h > m.brow_top + rules.forehead_above_brow))
    for s, name in ((1.0, "left_cheek"), (-1.0, "right_cheek")):
        beside_nose = s * u > m.nose_half + rules.cheek_beside_nose
        put(name, face & beside_nose & (h < m.eye_low - rules.cheek_below_eye) & (h > m.corner_h - rules.beard_below_corner))
    neck_top = m.chin - rules.neck_below_chin
    rise = rules.beard_slope * np.clip(np.abs(u) - m.corner_u - rules.beard_beside_corner, 0, None)
    beard_line = np.minimum(m.corner_h - rules.beard_below_corner + rise, m.nose_tip + rules.beard_cap_above_nose_tip)
    ahead_of_ears = f > m.ear_centre - rules.beard_behind_ear
    put("beard_zone", (h < beard_line) & (h >= neck_top) & ahead_of_ears)
    mouth_wide = np.abs(u) < m.corner_u + rules.mustache_beside_corner
    outer = m.lips_outer
    nose_end = m.nose_base - rules.mustache_below_nose_share * (m.nose_base - m.corner_h)
    below_nose = h < nose_end
    lip_top = float(np.nanmax(lh[outer]))  # the zone reaches down to the upper lip (lips are put over it later)
    above_lip = h > max(m.corner_h, min(lip_top, m.nose_base - rules.mustache_height))
    put("mustache_zone", seen & front_half & mouth_wide & below_nose & above_lip)
    in_lips = _inside(luh[outer], uh, rules.lips_grow) & front_half
    mouth = (f > np.nanmin(lf[outer]) - rules.mouth_depth) & (f < np.nanmax(lf[outer]))
    lips = in_lips & seen
    skin = seen & np.isin(label, ["forehead", "left_cheek", "right_cheek"])
    skin_tone = _luminance(colours, skin)
    if skin_tone is not None:
        lum = _luminance(colours)
        with np.errstate(invalid="ignore", divide="ignore"):
            green_over_red = colours[:, 1] / np.maximum(colours[:, 0], 1e-6)
        skin_red = float(np.nanmedian(green_over_red[skin]))
        red = lips & (green_over_red < (1 - rules.lips_redder) * skin_red) & (lum > rules.lips_min_light * skin_tone)
        lips = _by_colour(lips, lips, red, uh, rules.lips_close, rules.lips_min_red)
    put("lips", lips | (in_lips & ~seen & mouth))  # unseen elements just behind the lips: the mouth (teeth, tongue)
    nose = _inside(_hull(luh[landmark_indices("nose")]), uh, rules.nose_grow) & (h > nose_end)
    put("nose", seen & front_half & nose)  # grown sideways and up; below the base the mustache zone begins
    for name in ("left_brow", "right_brow"):
        landmark_brow = _outline(luh, _chains(name), rules.brow_thickness)
        brow = seen & front_half & _inside(landmark_brow, uh, rules.brow_grow)
        if skin_tone is not None:
            zone = seen & front_half & _inside(_outline(luh, _chains(name)), uh, rules.brow_zone_grow)
            local = np.percentile(lum[zone], 90) if zone.sum() >= 10 else skin_tone  # the skin round this brow
            dark = zone & (lum < (1 - rules.brow_darker) * local)
            reference = seen & front_half & _inside(landmark_brow, uh)  # the bar: the landmark brow, not grown
            brow = _by_colour(brow, zone, dark, uh, rules.brow_close, rules.brow_min_dark, reference)
        put(name, brow)
    front_weight = np.cos(np.radians(np.clip(side, 0, 90)))
    back_weight = np.clip(-np.cos(np.radians(side)), 0, None)
    back_line = m.corner_h - rules.hairline_back_below_corner
    hairline = np.where(
        side <= 90,
        m.oval_top + (m.brow_mid - m.oval_top) * (1 - front_weight) ** 2,
        m.brow_mid + (back_line - m.brow_mid) * back_weight,
    )
    put("scalp", h > hairline)
    for s, name in ((1.0, "left_ear"), (-1.0, "right_ear")):
        box = (h > m.nose_tip + rules.ear_above_nose_tip) & (h < rules.ear_above_eye)
        box &= np.abs(f - m.ear_centre) < rules.ear_half_depth
        put(name, (s * azimuth > rules.ear_min_azimuth) & box)
    put("neck", h < neck_top)
    put("clothing", h < _clothing_height(u, h, neck_top, rules.shoulder_widening))
    for name in ("left_eye", "right_eye"):
        ids = landmark_indices(name)
        socket = f > np.nanmin(lf[ids]) - rules.eye_depth  # unseen but just behind the lids: the eyeball
        outline = _outline(luh, _chains(name))
        seen_eye = _inside(outline, uh, rules.eye_grow) & seen
        contour = front_half & (seen_eye | (_inside(outline, uh, rules.eyeball_grow) & socket & ~seen))
        put(name, _eye(name, lifted, contour & seen, contour, pieces, rules.eyeball_max_share))
    return label
