"""Cut facial parts out of the segments along face regions (a departure from the paper).

On real heads a facial part touches others of its channel over the surface itself (brows run into
the hairline, a goatee into the sideburns), the lips are skin-coloured, and an eye spreads over
several channels (iris, sclera, lashes). Clustering inside a channel cannot cut those apart, but
the face regions (landmark-derived, or the rig's own) say where each part may lie. For every *split
part* (brows, eyes, lips, mustache, beard, clothing) the Gaussians of its region become one segment,
gathered from every segment and channel they were clustered into; strand parts (brows, beard,
mustache) only what looks like hair (darker than the skin, or unlike it), so the skin of a beardless chin stays
skin (without colours: only from channels other than the skin's).
What is left of each segment keeps its id.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from faceparts_pipeline.parameters import code_only, setting
from faceparts_pipeline.segment.cluster import NOISE
from faceparts_pipeline.segment.hair_parts import BROWS, HairSettings, reach_graph, spacing

log = logging.getLogger(__name__)
SKIN = "skin"
MIN_SHOWN = 0.1  # the fill-in judges only Gaussians the views show at least this much of in all (as the ground truth)


SEMANTIC_REGIONS = {  # rig region -> part name
    "scalp": "hair",
    "left_brow": "left_eyebrow",
    "right_brow": "right_eyebrow",
    "left_eye": "left_eye",
    "right_eye": "right_eye",
    "beard_zone": "beard",
    "mustache_zone": "mustache",
    "lips": "lips",
    "clothing": "clothing",
    **dict.fromkeys(("neck", "skin", "forehead", "nose", "left_cheek", "right_cheek", "left_ear", "right_ear"), "skin"),
}


@dataclass(frozen=True)
class SemanticSettings:
    """``segment.semantic``: the part each region names, and which parts must look like strands."""

    regions: dict[str, str] = setting(SEMANTIC_REGIONS)
    strand_parts: tuple[str, ...] = setting(("hair", "beard", "mustache", "left_eyebrow", "right_eyebrow"))
    min_elongation: float = setting(2.0, gt=0)  # median longest / second axis of a strand part's splats


@dataclass(frozen=True)
class HairRule:
    """``segment.split.hair``: the hair segment cleaned along the regions (:func:`hair_by_regions`)."""

    enabled: bool = setting(True)  # false: the hair segment is what clustering made of it
    min_shown: float = setting(0.85, ge=0, le=1)  # a scalp Gaussian joins the hair when a view shows this share of it
    darker: float | None = setting(0.4, ge=0, lt=1)  # off the scalp, the hair keeps only what is this much darker than skin
    never_in: tuple[str, ...] = setting(
        (
            "nose", "left_cheek", "right_cheek", "lips", "mustache_zone", "beard_zone",
            "left_brow", "right_brow", "left_eye", "right_eye",
        )
    )  # fmt: skip


@dataclass(frozen=True)
class FillIn:
    """``segment.split.fill_in``: the parts that take what the renders show where they draw (:func:`fill_by_footprint`)."""

    enabled: bool = setting(True)
    parts: tuple[str, ...] = setting(("left_eyebrow", "right_eyebrow"))
    coverage: float = setting(0.35, gt=0, lt=1)  # a pixel is the part's where its Gaussians, rendered alone, cover this alpha
    near: float = setting(0.006, gt=0)  # metres: only Gaussians this close to one of the part's join it


@dataclass(frozen=True)
class SplitSettings:
    """``segment.split``: which parts are cut out along their regions, what a strand part takes, and the rules after."""

    enabled: bool = setting(True)
    parts: tuple[str, ...] = setting(
        ("left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips", "mustache", "beard", "clothing")
    )
    # given colours: a strand part takes only Gaussians darker than the skin by this share of its luminance (brows are
    # darker than the skin they grow on; None: no colour rule); where the hair parts grow, beard and mustache take what
    # differs in look from the skin by grow.contrast instead (hair_parts.unlike_skin)
    strand_darker: float | None = setting(0.3, ge=0, lt=1)
    # given opacities: a strand part takes only Gaussians at least this opaque (0: all). LAM heads draw ink lines and
    # the shading round brows and a goatee with faint dark Gaussians that a person does not see as hair. Chosen on
    # p2-1's test-bed brows (brows by look alone: 42 / 43 / 42 of 44 at 0.7 or more at 0.15 / 0.1875 / 0.225), checked on
    # nyx's (44 of 44 over +-25%)
    strand_min_opacity: float = setting(0.1875, ge=0, lt=1)
    strand_seen: bool = setting(True)  # opacity judged as seen (grouping.seen_opacity); false: raw opacity
    grow: HairSettings = setting(HairSettings())  # the hair parts grown on (hair_parts.extend_parts)
    fill_in: FillIn = setting(FillIn())
    hair: HairRule = setting(HairRule())
    min_size: int = code_only(10, ge=1)  # Gaussians; group_segments sets it to segment.dbscan.min_samples

    @property
    def fill_parts(self) -> tuple[str, ...]:
        """The parts the fill-in runs on (none where it is off)."""
        return self.fill_in.parts if self.fill_in.enabled else ()


def skin_channel(channels: np.ndarray, part_of_gaussian: np.ndarray, hair: str = "hair") -> int | None:
    """The channel that carries the skin: the largest share of its Gaussians on skin regions (forehead, cheeks,
    nose, neck, ears), not counting those on the scalp (skin under hair counts for neither). None without regions."""
    channels = np.asarray(channels)
    parts = np.asarray(part_of_gaussian, dtype=object)
    shares = {}
    for c in np.unique(channels):
        mine = (channels == c) & (parts != hair)
        if mine.sum():
            shares[int(c)] = float((parts[mine] == SKIN).mean())
    if not shares or max(shares.values()) == 0:
        return None
    return max(shares, key=shares.get)


def looks_like_strands(channel: int, elongation: np.ndarray, skin: int | None, min_elongation: float) -> bool:
    """Whether a segment may be a strand part (hair, brows, beard): elongated splats, or not a skin channel.

    Procedural strands are long thin splats; on real captures a brow or a goatee is no more elongated
    than skin, but the bottleneck gives it another channel than the skin around it.
    """
    elongated = len(elongation) > 0 and float(np.median(elongation)) >= min_elongation
    return elongated or (skin is not None and channel != skin)


def split_parts(
    channels: np.ndarray,
    clusters: np.ndarray,
    part_of_gaussian: np.ndarray,
    strand_parts: set[str],
    settings: SplitSettings,
    colours: np.ndarray | None = None,
    opacity: np.ndarray | None = None,
    exclude: np.ndarray | None = None,
    elongation: np.ndarray | None = None,
    min_elongation: float = 2.0,
    looks_like_hair: np.ndarray | None = None,
    skin: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, tuple[int, int]]]:
    """New ``(channel, cluster)`` per Gaussian and the ``(channel, cluster)`` of each part made: each split part's
    region becomes one segment of its own.

    ``part_of_gaussian`` is the part name each Gaussian's region maps to ('' where none). A part's segment
    is filed under the channel most of its Gaussians come from, with the next free cluster id there;
    dropped noise stays dropped. Given ``colours`` (RGB per Gaussian), strand parts keep only Gaussians
    darker than the skin (``settings.strand_darker``), whatever their channel: a chin's skin stays skin by its
    look. Without colours they keep only Gaussians off the skin's channel. Given ``opacity`` (0..1 per Gaussian),
    they keep only those at least ``settings.strand_min_opacity`` opaque.
    ``exclude`` marks Gaussians no region part takes. Given ``elongation`` (longest / second axis per Gaussian), a
    strand splat (>= ``min_elongation``) may come from the skin's channel too: drawn hair is hair whatever its channel.
    Given ``looks_like_hair`` (:func:`~faceparts_pipeline.segment.hair_parts.unlike_skin`), the parts that grow on
    (``settings.grow.parts``) but the brows, i.e. the beard and mustache, take only those Gaussians in place of the
    darker rule: a blond or grey beard is lighter than the skin, or about as light, and differs from it all the same
    (the brows keep the darker rule and grow on from what it keeps). ``skin`` marks the Gaussians
    whose luminance is the skin's for the darker rule (:func:`~faceparts_pipeline.segment.hair_parts.skin_reference`);
    None: every Gaussian of the skin part.
    """
    channels, clusters = np.asarray(channels).astype(np.int32), np.asarray(clusters).astype(np.int32)
    parts = np.asarray(part_of_gaussian, dtype=object)
    named: dict[str, tuple[int, int]] = {}
    if len(parts) != len(channels):
        return channels.copy(), clusters.copy(), named
    skin_of = skin_channel(channels, parts)
    dark = _darker_than_skin(colours, parts == SKIN if skin is None else np.asarray(skin), settings.strand_darker)
    out_channels, out_clusters = channels.copy(), clusters.copy()
    next_id = {int(c): int(clusters[channels == c].max(initial=NOISE)) + 1 for c in np.unique(channels)}
    for part in settings.parts:
        take = (parts == part) & (clusters != NOISE)
        if exclude is not None:
            take &= ~exclude
        by_look = looks_like_hair is not None and part in settings.grow.parts and part not in BROWS
        # a strand part is told from the skin by its look where there is a rule for it; only without one by its channel
        # (unless drawn as a strand): the network files a few dark, opaque brow Gaussians with the skin, and which ones
        # changes from one training to the next (p2-1's right brow 0.63-0.76 over test-bed variants whose brows are the
        # same Gaussians; with the look alone 0.76-0.78, and no beard or mustache moves)
        if part in strand_parts and by_look:
            take &= looks_like_hair
        elif part in strand_parts and dark is not None:
            take &= dark
        elif part in strand_parts and skin_of is not None:
            take &= (channels != skin_of) if elongation is None else (channels != skin_of) | (elongation >= min_elongation)
        if part in strand_parts and opacity is not None and settings.strand_min_opacity > 0 and len(opacity) == len(parts):
            take &= np.asarray(opacity) >= settings.strand_min_opacity
        if take.sum() < (settings.grow.seed_min if by_look else settings.min_size):  # a grown part is sized once grown
            continue
        values, counts = np.unique(channels[take], return_counts=True)
        channel = int(values[np.argmax(counts)])
        out_channels[take], out_clusters[take] = channel, next_id[channel]
        named[part] = (channel, next_id[channel])
        next_id[channel] += 1
        sources = {int(v): int(c) for v, c in zip(values, counts, strict=True)}
        log.info("%d Gaussians in the %s region make one segment (from channels %s)", take.sum(), part, sources)
    return out_channels, out_clusters, named


def fill_by_footprint(
    channels: np.ndarray,
    clusters: np.ndarray,
    named: Mapping[str, tuple[int, int]],
    positions: np.ndarray,
    coverage_votes: Callable[[np.ndarray, float], np.ndarray],
    settings: SplitSettings,
    elongation: np.ndarray | None = None,
    min_elongation: float = 2.0,
) -> tuple[np.ndarray, np.ndarray]:
    """New ``(channel, cluster)``: each of ``settings.fill_parts`` also takes the Gaussians near it that the renders
    show mostly where it draws (a departure from the paper).

    ``coverage_votes(members, coverage)`` gives, per Gaussian, the share shown outside / inside the pixels the
    members cover (:meth:`faceparts_pipeline.render.visibility.AvatarViews.coverage_votes`). The strand rules keep
    what is dark, opaque and visible enough to be hair on its own; a LAM brow also holds light Gaussians between
    its strands and half-hidden inner ones that show only through it, which a person circling the brow takes with
    it, while the shading round it shows beside the brow and stays skin. Gaussians of another named part stay.
    A part drawn with strands (median ``elongation`` >= ``min_elongation``) is left as it is: its strands draw the
    hair themselves, and the skin showing between them is skin (the demo heads' brows fell to 0.93 with it).
    """
    channels, clusters = np.asarray(channels).astype(np.int32).copy(), np.asarray(clusters).astype(np.int32).copy()
    positions = np.asarray(positions, dtype=np.float64)
    parts = [part for part in settings.fill_parts if part in named]
    segment_of = {part: (channels == c) & (clusters == k) for part, (c, k) in named.items()}
    if elongation is not None and len(elongation) == len(channels):
        stranded = {p for p in parts if np.median(elongation[segment_of[p]]) >= min_elongation}
        if stranded:
            log.info("no fill-in for %s: drawn with strands", sorted(stranded))
        parts = [p for p in parts if p not in stranded]
    if not parts:
        return channels, clusters
    taken = np.any(list(segment_of.values()), axis=0)  # what a named part holds stays there
    votes = coverage_votes(np.stack([segment_of[part] for part in parts]), settings.fill_in.coverage)  # one pass for all
    for part, part_votes in zip(parts, votes, strict=True):
        channel, cluster = named[part]
        members = segment_of[part]
        distance, _ = cKDTree(positions[members]).query(positions, distance_upper_bound=settings.fill_in.near)
        inside = (part_votes[:, 1] > part_votes[:, 0]) & (part_votes.sum(axis=1) >= MIN_SHOWN)
        join = np.isfinite(distance) & inside & ~taken & (clusters != NOISE)
        channels[join], clusters[join] = channel, cluster
        taken |= join
        log.info("%s (c%d_s%d): %d Gaussians shown where it draws join it", part, channel, cluster, int(join.sum()))
    return channels, clusters


def _darker_than_skin(colours: np.ndarray | None, skin: np.ndarray, share: float | None) -> np.ndarray | None:
    """Which Gaussians are darker than the median luminance of the ``skin`` Gaussians by ``share`` (None without
    colours or skin)."""
    if colours is None or share is None or len(colours) != len(skin) or not skin.any():
        return None
    luminance = np.asarray(colours, dtype=np.float64).mean(axis=1)
    return luminance < (1.0 - share) * float(np.median(luminance[skin]))


def part_names(regions: np.ndarray | None, region_names: dict[str, str]) -> np.ndarray:
    """The part name each Gaussian's region maps to ('' where none maps, or the avatar has no regions)."""
    if regions is None:
        return np.empty(0, dtype=object)
    return np.array([region_names.get(str(r), "") for r in regions], dtype=object)


def hair_segment_of(channels: np.ndarray, clusters: np.ndarray, regions: np.ndarray, scalp: str = "scalp") -> tuple[int, int]:
    """The ``(channel, cluster)`` holding most of the scalp region's Gaussians (the hair segment before its clean-up)."""
    on_scalp = (np.asarray(regions).astype(str) == scalp) & (np.asarray(clusters) != NOISE)
    pairs, counts = np.unique(np.stack([channels[on_scalp], clusters[on_scalp]], axis=1), axis=0, return_counts=True)
    return int(pairs[np.argmax(counts)][0]), int(pairs[np.argmax(counts)][1])


def hair_by_regions(
    channels: np.ndarray,
    clusters: np.ndarray,
    regions: np.ndarray,
    settings: SplitSettings,
    shown: np.ndarray | None = None,
    colours: np.ndarray | None = None,
    scalp: str = "scalp",
    hair_segment: tuple[int, int] | None = None,
    positions: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """New ``(channel, cluster)``: the hair segment cleaned along the face regions (a departure from the paper).

    The hair segment is the one holding most of the scalp region's Gaussians. Clustering over the surface lets
    it run from the hairline down dark lines of the face (LAM draws nostrils, lids and jaw lines with dark
    Gaussians) and leaves the hair's light strands and highlights in the skin's channels. So: its Gaussians in
    the face's own regions (``settings.hair.never_in``), and those off the scalp that are not darker than the
    skin by ``settings.hair.darker``, leave it for one segment of their own; every scalp Gaussian that some
    view shows (``shown`` >= ``settings.hair.min_shown``: on the outside, not the skin under the hair) joins it.
    ``hair_segment`` names the hair segment where it is known (the grown hair part). Given ``positions``, what is
    left of it off the scalp must hang from the scalp: a piece out of reach of every scalp Gaussian (a dark lip a
    full beard hid from the landmarks, clustered with the hair through the beard) leaves it too.
    """
    channels, clusters = np.asarray(channels).astype(np.int32), np.asarray(clusters).astype(np.int32)
    regions = np.asarray(regions).astype(str)
    on_scalp = (regions == scalp) & (clusters != NOISE)
    if len(regions) != len(channels) or not on_scalp.any():
        return channels.copy(), clusters.copy()
    hair_channel, hair_cluster = hair_segment or hair_segment_of(channels, clusters, regions, scalp)
    hair = (channels == hair_channel) & (clusters == hair_cluster)
    leave = hair & np.isin(regions, list(settings.hair.never_in))
    if colours is not None and settings.hair.darker is not None and len(colours) == len(regions):
        skin_regions = ("forehead", "left_cheek", "right_cheek", "nose", "neck")
        luminance = np.asarray(colours, dtype=np.float64).mean(axis=1)
        reference = np.isin(regions, skin_regions)
        if reference.any():
            light = luminance >= (1.0 - settings.hair.darker) * float(np.median(luminance[reference]))
            leave |= hair & (regions != scalp) & light
    if positions is not None and len(positions) == len(regions):
        leave |= _off_the_scalp(np.asarray(positions, dtype=np.float64), hair & ~leave, regions == scalp, settings.grow)
    out_channels, out_clusters = channels.copy(), clusters.copy()
    if leave.any():
        out_clusters[leave] = int(clusters[channels == hair_channel].max()) + 1
    join = np.zeros(len(regions), dtype=bool)
    if shown is not None and len(shown) == len(regions):
        join = on_scalp & ~hair & (np.asarray(shown) >= settings.hair.min_shown)
        out_channels[join], out_clusters[join] = hair_channel, hair_cluster
    log.info(
        "hair (c%d_s%d): %d Gaussians on the face or lighter than the skin leave it, %d shown scalp Gaussians join it",
        hair_channel, hair_cluster, int(leave.sum()), int(join.sum()),
    )  # fmt: skip
    return out_channels, out_clusters


def _off_the_scalp(positions: np.ndarray, hair: np.ndarray, on_scalp: np.ndarray, grow: HairSettings) -> np.ndarray:
    """Which of the ``hair`` Gaussians lie in pieces (joined within ``grow``'s reach, as the hair parts grow) holding
    no scalp one."""
    members = np.flatnonzero(hair)
    if not len(members):
        return np.zeros(len(hair), dtype=bool)
    graph = reach_graph(positions, members, grow.neighbours, grow.reach * spacing(positions))
    _, piece = connected_components(graph, directed=False)
    hanging = np.isin(piece, np.unique(piece[on_scalp[members]]))
    out = np.zeros(len(hair), dtype=bool)
    out[members[~hanging]] = True
    return out
