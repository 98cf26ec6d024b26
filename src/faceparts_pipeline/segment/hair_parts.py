"""Facial-hair parts that follow the hair: zones seed and name them, the hair's own look says where they end.

A departure from the paper, which names the segments clustering finds. On real heads a mustache, a goatee or a
thick brow runs on over the surface past its landmark zone (over the lip, down the neck, up into the hairline), so a
zone that cuts a part cuts it short. Here what a zone cut out (:func:`~faceparts_pipeline.segment.region_split.split_parts`)
only seeds the part, which grows on through the Gaussians that look like it, and a part is named only where it
differs in look from the skin.

Looks are compared in CIELAB as a Gaussian *shows* over the skin: its colour composited at the opacity it is seen
with, so a faint dark shading splat looks nearly like skin and an opaque strand like itself.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from faceparts_pipeline.parameters import code_only, setting
from faceparts_pipeline.segment.cluster import NOISE

log = logging.getLogger(__name__)

HAIR_PARTS = ("hair", "left_eyebrow", "right_eyebrow", "mustache", "beard")  # named only where they look unlike skin
SKIN_REFERENCE = ("nose", "forehead")  # skin no beard covers (and a fringe mostly leaves bare)
BROWS = ("left_eyebrow", "right_eyebrow")
NEVER_HAIR = ("left_eye", "right_eye")  # lashes and irises are the eye's
REFERENCE_ZONES = {"skin": SKIN_REFERENCE, "clothing": ("clothing",), "lips": ("lips",)}  # what hair is told from
# where a grown part never grows: no beard covers the nose (MediaPipe's nose reaches down to where a mustache starts:
# 21-30 of a full mustache's Gaussians on nyx lie in it)
BARE_OF = {"beard": ("nose",)}
# where a beard grows too, the cheeks are the beard's: a full beard's cheek hair beside the mustache's ends lies nearer
# the mustache's seed (nyx's brown beard: 1.7 spacings from it, 7.4 from the beard's) and went with it
BEARDS_OF = ("left_cheek", "right_cheek")


@dataclass(frozen=True)
class HairSettings:
    """``segment.split.grow``: what a part must look like, and how it grows."""

    enabled: bool = setting(True)  # false: zones cut the parts out, nothing grows on
    # CIELAB units from the skin's look that what a part grows into must reach; also how far apart a part's look and the
    # hair's must lie for what both reach to go by look. Chosen on nyx's test-bed styles, checked on p2-1's: with the
    # seed at 15, 9.375-15.625 (+-25%) keep every part that reaches 0.7 (docs/testbed.md)
    contrast: float = setting(12.5, gt=0)
    # ... and that a part's seed in its zone must reach, Gaussian by Gaussian and by its seen-weighted median: a bar above
    # the growth's, as Canny's hysteresis (a clear seed, then growth through what is fainter but joined to it), so
    # that shading alone in a zone seeds nothing (p2-1's shaved mustache zone's at 11.25) while a part's fainter edge
    # still joins it. With the growth at 12.5: 11.875-17.5 (-21% / +17%); at 18.75 nyx's blond full beard's
    # mustache seeds too little (0.76 -> 0.63)
    seed_contrast: float = setting(15.0, gt=0)
    # the parts that grow on: the beard and mustache from a seed cut by its look, the brows from what the strand rules
    # keep (strand_darker), never into the hair (test bed: thick, bushy and joined brows 0.73-0.97 -> 0.91-1.00, and
    # every one of the 88 brows >= 0.73; from a seed cut by look, as the beard's, nyx's faint brows fell to 0.25-0.68)
    parts: tuple[str, ...] = setting(("mustache", "beard", "left_eyebrow", "right_eyebrow"))
    # the hair is named hair only where, by its seen-weighted median, it differs from the skin by this (a bald scalp is
    # skin): bald LAM scalps lie 4.1 / 4.6 from their skin, the lightest hair seen (the tiny plain-3DGS demo capture)
    # 10.0, LAM hair 20-21, the demo heads' 34-39; the bar sits between, 7.5 (holds from 4.6 to 10: -39% / +33%)
    hair_contrast: float = setting(7.5, gt=0)
    # each Gaussian is joined to this many nearest look-alikes (test bed, both heads: 4-8 keep every part that reaches
    # 0.7 now that the growth also follows the mesh; by the reach alone, at 4 p2-1's chin strap fell 0.73 -> 0.62) ...
    neighbours: int = code_only(6, ge=1)
    # ... no farther than this many of the avatar's median spacings (test bed, all 44 variants: 6.75-12.5 keep every part
    # that reaches 0.7, -16% / +56%; at 6 p2-1's pencil mustache's seed falls apart into pieces, and the smaller are left
    # out: 0.81 -> 0.65. At the window's middle, 9, his own goatee falls 0.42 -> 0.38 and the seed's bar holds less)
    reach: float = code_only(8.0, gt=0)
    # Gaussians no view shows this much of (inner surfaces) are never taken, nor looked at for the skin's, clothing's and
    # lips' looks (test bed: 0.075-0.125 keep every part that reaches 0.7; the largest move p2-1's bald variant's
    # goatee, 0.56 -> 0.48 at 0.125)
    min_seen: float = code_only(0.1, ge=0, le=1)
    # a grown part's seed in its zone needs only this many Gaussians (a pencil mustache sits mostly in the lips region,
    # a few strands in its zone); it is named only once grown to the segments' smallest size
    seed_min: int = code_only(3, ge=1)
    # a grown part's seed keeps only its pieces (joined within ``reach``) of at least this share of its heaviest, a
    # piece weighing how much its Gaussians are seen: the zone also holds what is dark beside the part (p2-1's ink jaw
    # lines, a strand of hair). A piece within ``reach`` of the hair must also be this share heavier than every piece
    # apart from it (main_pieces). The seeds' Gaussians lighter (darker) than the skin are a look of the parts only
    # where they weigh this share of the others
    # (lightness_sides: p2-1's grey beard's white strands, 0.98 of his dark ones; not his goatee's highlights, 0.09,
    # at most 0.27 on his variants). Chosen on p2-1's styles (nyx's pieces do not move over 0.375-1): no part moves
    # from 0.45 to 0.75 (-25% / +25%); at 0.375 nyx's grey beard's darker strands (0.39) count too, and it rises; at 1
    # only the largest piece seeds (on his soul-patch variant a strand of his hair)
    piece_share: float = code_only(0.6, ge=0, le=1)


def lab(colours: np.ndarray) -> np.ndarray:
    """sRGB in [0, 1] -> CIELAB (D65), by OpenCV's conversion."""
    rgb = np.clip(np.asarray(colours, dtype=np.float32), 0.0, 1.0).reshape(-1, 1, 3)
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab).reshape(-1, 3).astype(np.float64)


def spacing(positions: np.ndarray) -> float:
    """The avatar's own spacing: the median distance from a Gaussian to its nearest neighbour."""
    distance, _ = cKDTree(positions).query(positions, k=2)
    return float(np.median(distance[:, 1]))


def reach_graph(positions: np.ndarray, members: np.ndarray, neighbours: int, cap: float) -> csr_matrix:
    """Symmetric graph joining each member to its ``neighbours`` nearest members (no farther than ``cap``), weighted
    by distance: it follows the hair's own density, dense lips and sparse brows alike."""
    points = positions[members]
    n = len(members)
    k = min(neighbours + 1, n)
    if k < 2:  # a lone member (a seed of one Gaussian) has no neighbours to join
        return csr_matrix((n, n))
    distance, index = cKDTree(points).query(points, k=k, distance_upper_bound=cap)
    rows = np.repeat(np.arange(n), k - 1)
    cols, d = index[:, 1:].ravel(), distance[:, 1:].ravel()
    ok = np.isfinite(d)
    rows, cols, d = rows[ok], cols[ok], np.maximum(d[ok], 1e-9)
    graph = coo_matrix((d, (rows, cols)), shape=(n, n)).tocsr()  # one entry per (i, j): kNN lists hold no repeats
    return graph.maximum(graph.T)


def surface_graph(positions: np.ndarray, members: np.ndarray, binding: np.ndarray, adjacency: csr_matrix) -> csr_matrix:
    """Symmetric graph joining members bound to faces that share a vertex (``adjacency``:
    :func:`~faceparts_pipeline.segment.surface.face_adjacency`), weighted by distance: where the mesh is sparse (LAM's
    jaw, 2-6 mm between vertices, one Gaussian each) neighbours on the surface lie farther apart than ``reach``."""
    faces_of = np.asarray(binding, dtype=np.int64)[members]
    n = len(members)
    incidence = csr_matrix((np.ones(n), (np.arange(n), faces_of)), shape=(n, adjacency.shape[0]))
    near = (incidence @ adjacency.astype(np.float64) @ incidence.T).tocoo()
    ok = near.row != near.col
    rows, cols = near.row[ok], near.col[ok]
    points = np.asarray(positions, dtype=np.float64)[members]
    d = np.maximum(np.linalg.norm(points[rows] - points[cols], axis=1), 1e-9)
    return coo_matrix((d, (rows, cols)), shape=(n, n)).tocsr()


def _radius(points: np.ndarray) -> float:
    """RMS distance of points from their centroid (1 where there are none)."""
    if not len(points):
        return 1.0
    return float(np.sqrt(((points - points.mean(axis=0)) ** 2).sum(axis=1).mean())) or 1.0


def seen_colour(colours: np.ndarray, seen: np.ndarray, skin: np.ndarray) -> np.ndarray:
    """The CIELAB colour each Gaussian shows over the skin: its own colour composited at its seen opacity."""
    alpha = np.clip(np.asarray(seen, dtype=np.float64), 0.0, 1.0)[:, None]
    return alpha * lab(colours) + (1.0 - alpha) * skin


def reference_looks(shows: np.ndarray, regions: np.ndarray, visible: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The median shown colour of what hair is told apart from: skin, clothing, lips (those the head has), over the
    Gaussians some view shows (``visible``, where the zone has any): what no view shows is no look of the zone
    (no view shows 47% of demo_04's lips; with them the beard and mustache grew over 22 of its lips, with the lips'
    look taken without them over 18)."""
    looks = {}
    for name, z in REFERENCE_ZONES.items():
        zone = np.isin(regions, z)
        if visible is not None and (zone & visible).any():
            zone &= visible
        if zone.any():
            looks[name] = np.median(shows[zone], axis=0)
    return looks


def unlike_skin(
    colours: np.ndarray, seen: np.ndarray, regions: np.ndarray, contrast: float, visible: np.ndarray | None = None
) -> np.ndarray | None:
    """Which Gaussians show, over the skin, at least ``contrast`` (CIELAB) from each of the skin's, clothing's and lips'
    looks (:func:`reference_looks`): what may be hair whatever its colour (dark, blond, grey or red). None where the
    head has no skin regions."""
    looks = shown_looks(colours, seen, regions, visible)
    return None if looks is None else looks[2] >= contrast


def shown_looks(
    colours: np.ndarray, seen: np.ndarray, regions: np.ndarray, visible: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``(skin, shows, to_reference)``: the skin's CIELAB look, what each Gaussian shows over it, and how far that
    lies from the nearest of the skin's, clothing's and lips' looks (taken over the ``visible`` Gaussians,
    :func:`reference_looks`). None where the head has no skin regions."""
    regions = np.asarray(regions).astype(str)
    skin = skin_look(colours, regions)
    if skin is None:
        return None
    shows = seen_colour(colours, seen, skin)
    references = reference_looks(shows, regions, visible)
    return skin, shows, np.min([np.linalg.norm(shows - ref, axis=1) for ref in references.values()], axis=0)


def weighted_median(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Median of ``values`` (n or n x d, per column) with each row counted by its weight (numpy has no weighted
    median; ``np.percentile(..., weights=)`` needs the inverted-CDF method, which this is)."""
    values = np.asarray(values, dtype=np.float64)
    return np.percentile(values, 50, axis=0, weights=np.asarray(weights, dtype=np.float64), method="inverted_cdf")


def lightness_sides(shows: np.ndarray, weight: np.ndarray, seeds: np.ndarray, skin: np.ndarray, share: float) -> np.ndarray:
    """Which sides of the skin's lightness (darker, lighter) a head's facial hair shows: those its seeds (a mask, the
    beard's and the mustache's together) weigh at least ``share`` of the other side.

    A grey beard is dark and white strands (p2-1's: 0.98 of each other by seen weight), a blond one lighter than the
    skin with darker strands among them (nyx's: 0.35); a dark beard's few highlights, skin as light as his white skin
    can be, are no side of their own (p2-1's own goatee: 0.09; at most 0.27 on his test-bed variants). Pooled over the
    head's parts, since a beard and its mustache are one colour.
    """
    seeds = np.asarray(seeds, dtype=bool)
    darker = shows[:, 0] < skin[0]
    mass = np.array([weight[seeds & darker].sum(), weight[seeds & ~darker].sum()])
    return (mass > 0) & (mass >= share * mass.max())


def part_looks(shows: np.ndarray, weight: np.ndarray, members: np.ndarray, skin: np.ndarray, sides: np.ndarray) -> np.ndarray:
    """A part's looks (k x 3 CIELAB): the seen-weighted median of its Gaussians on each of the head's ``sides`` of the
    skin's lightness (:func:`lightness_sides`). One median over a grey beard lies between its dark and white strands,
    on the skin's shading, and moves from one to the other with a single strand."""
    members = np.asarray(members, dtype=bool)
    darker = shows[:, 0] < skin[0]
    on = [members & side for side, kept in zip((darker, ~darker), sides, strict=True) if kept]
    on = [side for side in on if side.any()] or [members]
    return np.array([weighted_median(shows[side], weight[side]) for side in on])


def skin_reference(regions: np.ndarray) -> np.ndarray:
    """Which Gaussians show the skin's own look: the nose and forehead, which no beard covers (all skin where those
    are missing). A full beard darkens the cheeks and neck; judged against those, the brows and hair lost their
    lighter half."""
    regions = np.asarray(regions).astype(str)
    return np.isin(regions, SKIN_REFERENCE) if np.isin(regions, SKIN_REFERENCE).any() else regions == "skin"


def skin_look(colours: np.ndarray, regions: np.ndarray) -> np.ndarray | None:
    """The skin's CIELAB colour: the median of :func:`skin_reference`."""
    zone = skin_reference(regions)
    return np.median(lab(np.asarray(colours)[zone]), axis=0) if zone.any() else None


def tails_to_mustache(
    channels: np.ndarray,
    clusters: np.ndarray,
    named: Mapping[str, tuple[int, int]],
    positions: np.ndarray,
    settings: HairSettings = HairSettings(),
) -> tuple[np.ndarray, np.ndarray]:
    """New ``(channel, cluster)``: pieces of the beard that hang off the mustache and are smaller than it join it.

    A horseshoe or drooping mustache runs down past the mouth corners into the beard zone, where its tails seed a
    "beard" of their own; a beard on the chin joined to the mustache (a circle beard) is larger than it and stays.
    """
    channels, clusters = np.asarray(channels).astype(np.int32).copy(), np.asarray(clusters).astype(np.int32).copy()
    if "beard" not in named or "mustache" not in named:
        return channels, clusters
    beard = (channels == named["beard"][0]) & (clusters == named["beard"][1])
    mustache = (channels == named["mustache"][0]) & (clusters == named["mustache"][1])
    positions = np.asarray(positions, dtype=np.float64)
    reach = settings.reach * spacing(positions)
    on_beard = np.flatnonzero(beard)
    count, piece = connected_components(reach_graph(positions, on_beard, settings.neighbours, reach), directed=False)
    gap, _ = cKDTree(positions[mustache]).query(positions[on_beard])
    size = int(mustache.sum())
    for p in range(count):
        inside = piece == p
        if gap[inside].min() <= reach and inside.sum() < size:  # within reach of the mustache
            moved = on_beard[inside]
            channels[moved], clusters[moved] = named["mustache"]
            log.info("%d beard Gaussians hang off the mustache (%d): its tails, they join it", len(moved), size)
    return channels, clusters


def main_pieces(
    positions: np.ndarray,
    members: np.ndarray,
    reach: float,
    neighbours: int,
    share: float,
    hair: np.ndarray | None = None,
    weight: np.ndarray | None = None,
) -> np.ndarray:
    """Which of ``members`` (a mask) lie in a piece, joined within ``reach``, of at least ``share`` of the largest.

    A piece weighs the sum of its members' ``weight`` (how much each is seen; a count where None): a faint stroke of
    shading weighs little beside an opaque part, however many Gaussians the contrast bar lets into it (at a bar of
    11.875 a stroke of p2-1's ink beside his soul patch holds 26 Gaussians, as many as the patch, and weighs 12.2 to
    its 23.5). Given ``hair`` (a mask), a piece within ``reach`` of it must also be a ``share`` heavier than
    every piece apart from it: a strand hanging into the zone from the hair is the hair's, cut off by the zone,
    beside a small part (p2-1's soul patch, 26 Gaussians, and a strand of his hair, 27), while a full beard joined
    to the hair at its sideburns is the largest piece by far.
    """
    on = np.flatnonzero(members)
    keep = np.zeros(len(members), dtype=bool)
    if not len(on):
        return keep
    _, piece = connected_components(reach_graph(positions, on, neighbours, reach), directed=False)
    sizes = np.bincount(piece, weights=None if weight is None else np.asarray(weight, dtype=np.float64)[on])
    main = sizes >= share * sizes.max()
    if hair is not None and np.any(hair):
        gap, _ = cKDTree(positions[np.asarray(hair, dtype=bool)]).query(positions[on])
        touches = np.bincount(piece, weights=gap <= reach, minlength=len(sizes)) > 0
        main &= ~touches | (share * sizes >= sizes[~touches].max(initial=0))
    keep[on] = main[piece]
    return keep


def extend_parts(
    channels: np.ndarray,
    clusters: np.ndarray,
    named: Mapping[str, tuple[int, int]],
    positions: np.ndarray,
    colours: np.ndarray,
    seen: np.ndarray,
    shown: np.ndarray | None,
    regions: np.ndarray,
    settings: HairSettings = HairSettings(),
    min_size: int = 1,
    surface: tuple[np.ndarray, csr_matrix] | None = None,
) -> tuple[np.ndarray, np.ndarray, set[str]]:
    """New ``(channel, cluster)``: each facial-hair part that its zone cut out grows on along the surface through the
    Gaussians that look like it, wherever they lie; and the parts that do not differ in look from the skin.

    A part's looks are the median colours its Gaussians show over the skin (``seen`` opacity), each counted by how much
    it is seen, of those darker than the skin and of those lighter (:func:`part_looks`: a grey beard is both); a
    Gaussian looks like it when it lies at least ``settings.contrast`` from the skin's look and nearer to one of the
    part's looks than to the skin's, the clothing's and the lips' looks (the seed, cut out by ``settings.seed_contrast``,
    stands off the skin by more: hysteresis). The reach graph joins each Gaussian to its nearest look-alikes and,
    given ``surface`` (each Gaussian's face and the faces' adjacency), to those on faces that share a vertex with its
    own, where the mesh is sparser than the reach. Parts grow at once and share what
    they reach by nearest part along the reach graph, distance counted in each part's own size (so a drooping
    mustache meeting a goatee splits where they meet, and a full beard's jaw stays beard);
    they take from the lips, the clothing and the hair off the scalp (a mustache over the lip, a goatee over the
    collar), never from the eyes or another facial-hair part, and a beard never from the nose; a mustache takes a
    cheek only where no beard reaches it (a full beard covers the cheeks). A brow grows from what the strand rules kept
    in its zone (its main pieces, as a seed keeps), is never judged by its look and never takes from the hair: a
    fringe strand as dark as the brow is the hair's. A seed keeps only its
    main pieces (``settings.piece_share``, each weighed by how much its Gaussians are seen): what else is dark in
    the zone, apart from them, is not the part (a faint stroke of shading however many Gaussians it holds), nor is
    a strand hanging into the zone from the hair unless it outweighs the pieces apart from the hair (:func:`main_pieces`).
    The hair contests what it holds off the scalp by plain distance from the scalp; where a part's looks all lie
    ``settings.contrast`` or more from the hair's (a black chin strap under grey hair), what both reach goes to the
    nearer look instead: clustering files a chin strap's sideburns with the hair, which reaches them first.
    A grown part whose seed lies, by its seen-weighted median, nearer than ``settings.seed_contrast`` (CIELAB) to the
    skin's look, or the hair nearer than ``settings.hair_contrast``, is returned among the unlike ones: shading or a
    bald scalp, not hair; so is a grown part with no Gaussian left (a horseshoe's tails that were its beard's whole
    seed, moved into the mustache by :func:`tails_to_mustache`).
    """
    channels, clusters = np.asarray(channels).astype(np.int32).copy(), np.asarray(clusters).astype(np.int32).copy()
    positions = np.asarray(positions, dtype=np.float64)
    regions = np.asarray(regions).astype(str)
    grown = [p for p in settings.parts if p in named]
    if not [p for p in named if p in HAIR_PARTS]:
        return channels, clusters, set()
    visible = None if shown is None else np.asarray(shown) >= settings.min_seen  # what some view shows
    looks = shown_looks(colours, seen, regions, visible)
    if looks is None:
        return channels, clusters, set()
    skin, shows, to_reference = looks
    member_of = {p: (channels == named[p][0]) & (clusters == named[p][1]) for p in named}
    # a grown part whose seed is gone (a horseshoe's tails were the whole beard seed, and joined the mustache) names
    # nothing: it is left out of the growth and returned among the unlike parts
    empty = {p for p in grown if not member_of[p].any()}
    grown = [p for p in grown if p not in empty]
    reach = settings.reach * spacing(positions)
    weight = np.clip(np.asarray(seen, dtype=np.float64), 1e-6, 1.0)  # each Gaussian counted by how much it is seen
    for p in grown:  # the seed's pieces that weigh less, apart from the part, are not it: one unnamed segment
        kept = main_pieces(
            positions, member_of[p], reach, settings.neighbours, settings.piece_share, member_of.get("hair"), weight
        )
        apart = member_of[p] & ~kept
        if apart.any():
            c = named[p][0]
            clusters[apart] = clusters[channels == c].max() + 1
            member_of[p] = kept
            log.info("%s: %d Gaussians of its zone lie apart from it, in smaller pieces: not %s", p, int(apart.sum()), p)
    facial = np.any([member_of[p] for p in grown], axis=0) if grown else np.zeros(len(regions), dtype=bool)
    open_to = (clusters != NOISE) & ~np.isin(regions, NEVER_HAIR) & ~facial
    for p, members in member_of.items():  # other named parts keep theirs, but for lips, clothing and hair off the scalp
        if p in ("lips", "clothing"):  # a mustache over the lip, a goatee down over the collar
            continue
        if p == "hair":
            open_to &= ~(members & (regions == "scalp"))
            continue
        if p not in grown:
            open_to &= ~members
    if visible is not None:
        open_to &= visible
    contrast = np.linalg.norm(shows - skin, axis=1)
    hair_parts = [p for p in named if p in HAIR_PARTS and member_of[p].any()]
    # a part's looks: the medians of what its Gaussians show, each counted by how much it is seen (a hidden one barely),
    # on either side of the skin's lightness: a grey beard is dark and white strands (the beard and mustache pooled, and
    # the brows apart: dark brows over a blond beard are not a side of the beard)
    looks_of = {}
    for group in ([p for p in grown if p not in BROWS], [p for p in grown if p in BROWS]):
        seeds = np.any([member_of[p] for p in group], axis=0) if group else np.zeros(len(regions), dtype=bool)
        sides = lightness_sides(shows, weight, seeds, skin, settings.piece_share)
        looks_of.update({p: part_looks(shows, weight, member_of[p], skin, sides) for p in group if p in hair_parts})
    # the beard, the mustache and the hair are judged by their look; the brows keep their own rules (strand_darker,
    # fill-in) and only grow: judged so, nyx's faint brows fell out as "unlike" at contrast 12.5
    judged = [p for p in hair_parts if (p in grown and p not in BROWS) or p == "hair"]
    bar = {p: settings.hair_contrast if p == "hair" else settings.seed_contrast for p in judged}
    unlike = empty | {p for p in judged if weighted_median(contrast[member_of[p]], weight[member_of[p]]) < bar[p]}
    if not grown:  # no beard, mustache or brow seeded: nothing grows, the unlike parts are still named
        return channels, clusters, unlike
    distance = np.full((len(grown), len(positions)), np.inf)
    to_look = {}  # per grown part: how far each Gaussian's look lies from the nearest of the part's looks
    for i, p in enumerate(grown):
        if p in unlike:
            continue
        looks_like = open_to & ~np.isin(regions, BARE_OF.get(p, ())) & (contrast >= settings.contrast)
        if p in BROWS and "hair" in member_of:
            looks_like &= ~member_of["hair"]
        to_look[p] = np.min(np.linalg.norm(shows[:, None, :] - looks_of[p][None], axis=2), axis=1)
        looks_like &= to_look[p] < to_reference
        nodes = np.flatnonzero(looks_like | member_of[p])
        graph = reach_graph(positions, nodes, settings.neighbours, reach)
        if surface is not None:  # and along the mesh, where it is sparser than the reach
            graph = graph.maximum(surface_graph(positions, nodes, *surface))
        distance[i, nodes] = dijkstra(graph, directed=False, indices=np.flatnonzero(member_of[p][nodes]), min_only=True)
    if "hair" in named and "hair" not in unlike:  # the hair contests what it holds off the scalp, from the scalp
        hair = np.flatnonzero(member_of["hair"])
        graph = reach_graph(positions, hair, settings.neighbours, reach)
        sources = np.flatnonzero(regions[hair] == "scalp")
        if len(sources):
            hair_distance = np.full(len(positions), np.inf)
            hair_distance[hair] = dijkstra(graph, directed=False, indices=sources, min_only=True)
            distance = np.vstack([distance, hair_distance])
    if "beard" in grown and "mustache" in grown:  # a mustache takes a cheek only where no beard reaches it
        cheeks = np.isin(regions, BEARDS_OF) & np.isfinite(distance[grown.index("beard")])
        distance[grown.index("mustache"), cheeks] = np.inf
    joins = np.isfinite(distance[: len(grown)]).any(axis=0) & open_to
    # between the grown parts, distance counts in each part's own size (its seed's RMS radius): a full beard's jaw
    # lies nearer the mustache's ends than the beard zone's edge, yet is the beard's; the hair contests by plain distance
    radius = np.array([_radius(positions[member_of[p]]) for p in grown])
    nearest = np.argmin(distance[: len(grown)] / radius[:, None], axis=0)
    if len(distance) > len(grown):
        hair_wins = distance[len(grown)] < distance[nearest, np.arange(len(positions))]
        scalp = member_of["hair"] & (regions == "scalp")
        if scalp.any():  # where a part and the hair differ in look (a black chin strap, grey hair), what both reach goes by look
            hair_look = weighted_median(shows[scalp], weight[scalp])
            to_hair = np.linalg.norm(shows - hair_look, axis=1)
            for i, p in enumerate(grown):
                if p in unlike or np.min(np.linalg.norm(looks_of[p] - hair_look, axis=1)) < settings.contrast:
                    continue
                both = (nearest == i) & np.isfinite(distance[i]) & np.isfinite(distance[len(grown)])
                hair_wins = np.where(both, to_hair < to_look[p], hair_wins)
        nearest = np.where(hair_wins, len(grown), nearest)
    for i, p in enumerate(grown):
        take = joins & (nearest == i)
        channels[take], clusters[take] = named[p]
        if take.any():
            log.info("%s grows on by %d Gaussians that look like it", p, int(take.sum()))
        if int((member_of[p] | take).sum()) < min_size:  # a few stray strands in the zone that grew into nothing
            unlike.add(p)
    return channels, clusters, unlike
