"""Segments from channels: clustering inside each channel, then (optionally) parts cut out along face regions.

One function for the segment and sweep pipelines, so a sweep cell is exactly what ``kedro run
--pipelines=segment`` would produce with that cell's settings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from faceparts_pipeline.segment.cluster import PARAMS_SOURCE as PARAMS_FILE
from faceparts_pipeline.segment.cluster import cluster_channels
from faceparts_pipeline.segment.hair_parts import extend_parts, skin_reference, tails_to_mustache, unlike_skin
from faceparts_pipeline.segment.region_split import (
    fill_by_footprint,
    hair_by_regions,
    hair_segment_of,
    part_names,
    split_parts,
)
from faceparts_pipeline.segment.surface import face_adjacency

if TYPE_CHECKING:  # the settings module imports the network (torch); grouping needs only its types
    from faceparts_pipeline.segment.settings import SegmentSettings


@dataclass(frozen=True)
class Grouping:
    """Every Gaussian's filed channel and segment id within it (-1: dropped noise), and what clustering saw."""

    channel: np.ndarray
    cluster: np.ndarray
    was_noise: np.ndarray  # noise before attachment / keeping
    eps: dict[int, float]  # the eps each channel was clustered with (NaN where none applies)
    method: str
    noise: str
    # the part each Gaussian's segment was made as ('' where clustering made it): region parts and grown hair parts
    part: np.ndarray | None = None
    grown: bool = False  # hair parts were grown (then only a grown segment is named a hair part)


def seen_opacity(
    opacity: np.ndarray, shown: np.ndarray, elongation: np.ndarray | None = None, min_elongation: float = 2.0
) -> np.ndarray:
    """How opaque each Gaussian looks where a view shows it best: opacity x shown share. A strand splat (elongated at
    least ``min_elongation``) keeps its own opacity: in a volumetric beard or brow the outer strands hide the inner ones,
    which are hair all the same; a round splat is a patch of painted colour, and counts as much as it shows."""
    looks = np.asarray(opacity, dtype=np.float64) * np.asarray(shown, dtype=np.float64)
    if elongation is None:
        return looks
    return np.where(np.asarray(elongation) >= min_elongation, np.asarray(opacity, dtype=np.float64), looks)


def needs_views(segment: SegmentSettings) -> bool:
    """Whether grouping with these segment settings needs ``shown`` (the hair rule, strands judged as seen)."""
    return segment.split.enabled and (segment.split.hair.enabled or segment.split.strand_seen)


def needs_face_views(segment: SegmentSettings) -> bool:
    """Whether grouping with these segment settings needs ``coverage_votes`` (the fill-in)."""
    return segment.split.enabled and segment.split.fill_in.enabled


def group_segments(
    world: np.ndarray,
    channels: np.ndarray,
    segment: SegmentSettings,
    regions: np.ndarray | None = None,
    binding: np.ndarray | None = None,
    faces: np.ndarray | None = None,
    vertices: np.ndarray | None = None,
    colours: np.ndarray | None = None,
    opacity: np.ndarray | None = None,
    shown: np.ndarray | None = None,
    elongation: np.ndarray | None = None,
    coverage_votes: Callable[[np.ndarray, float], np.ndarray] | None = None,
) -> Grouping:
    """Cluster as ``segment.dbscan`` says, then split along ``regions`` (a region per Gaussian) where
    ``segment.split.enabled``; ``segment.semantic`` maps regions to part names, ``colours`` (RGB per
    Gaussian) let the brows keep only hair darker than the skin (``split.strand_darker``) and, where the hair parts grow
    (``split.grow``), the beard and mustache only what differs in look from the skin, ``opacity`` (0..1) only
    Gaussians opaque enough to be seen as hair (``split.strand_min_opacity``); ``shown`` (the largest share of each
    Gaussian a view round the head shows) lets the hair rule (``split.hair``) take the scalp's outside, and
    ``coverage_votes`` (:meth:`~faceparts_pipeline.render.visibility.AvatarViews.coverage_votes` of views of the
    face) lets ``split.fill_in``'s parts take what the renders show where they draw."""
    dbscan = segment.dbscan
    result = cluster_channels(world, channels, **asdict(dbscan), binding=binding, faces=faces, vertices=vertices)
    channel, cluster = result.channel, result.cluster
    if segment.split.enabled:
        if regions is None:
            raise ValueError(f"{PARAMS_FILE}: segment.split.enabled: the split needs the avatar's regions (none given)")
        semantic = segment.semantic
        settings = replace(segment.split, min_size=dbscan.min_samples)
        if settings.strand_seen and opacity is not None and shown is not None:
            opacity = seen_opacity(opacity, shown, elongation, semantic.min_elongation)
        grow = settings.grow if settings.grow.enabled else None
        growing = grow is not None and colours is not None and opacity is not None
        visible = None if shown is None or grow is None else np.asarray(shown) >= grow.min_seen  # what a view shows
        channel, cluster, named = split_parts(
            channel,
            cluster,
            part_names(regions, semantic.regions),
            set(semantic.strand_parts),
            settings,
            colours,
            opacity,
            elongation=elongation if growing else None,
            min_elongation=semantic.min_elongation,
            looks_like_hair=unlike_skin(colours, opacity, regions, grow.seed_contrast, visible) if growing else None,
            skin=skin_reference(regions),
        )
        if settings.hair.enabled and (np.asarray(regions).astype(str) == "scalp").any():
            named["hair"] = hair_segment_of(channel, cluster, regions)
            channel, cluster = hair_by_regions(
                channel, cluster, regions, settings, shown, colours, hair_segment=named["hair"], positions=world
            )
        if growing:
            # the tails of a drooping mustache, where they seeded a beard: before it grows, and where growing joined them
            channel, cluster = tails_to_mustache(channel, cluster, named, world, grow)
            channel, cluster, unlike = extend_parts(
                channel,
                cluster,
                named,
                world,
                colours,
                opacity,
                shown,
                regions,
                grow,
                settings.min_size,
                surface=None if binding is None or faces is None else (binding, face_adjacency(faces)),
            )
            named = {p: key for p, key in named.items() if p not in unlike}
            channel, cluster = tails_to_mustache(channel, cluster, named, world, grow)
        if settings.fill_parts and coverage_votes is not None:
            channel, cluster = fill_by_footprint(
                channel, cluster, named, world, coverage_votes, settings, elongation, semantic.min_elongation
            )
        part = np.full(len(channel), "", dtype=object)
        for name, (c, k) in named.items():
            part[(channel == c) & (cluster == k)] = name
        noise = result.was_noise.astype(bool)
        return Grouping(channel, cluster, noise, dict(result.eps), dbscan.method, dbscan.noise, part, grow is not None)
    return Grouping(channel, cluster, result.was_noise.astype(bool), dict(result.eps), dbscan.method, dbscan.noise)
