"""Segments from channels: clustering inside each channel, then (optionally) parts cut out along face regions.

One function for the segment and sweep pipelines, so a sweep cell is exactly what ``kedro run
--pipelines=segment`` would produce with that cell's settings.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from faceparts_pipeline.segment.cluster import cluster_channels, clustering_options
from faceparts_pipeline.segment.hair_parts import HairSettings, extend_parts, tails_to_mustache
from faceparts_pipeline.segment.region_split import (
    SplitSettings,
    fill_by_footprint,
    hair_by_regions,
    hair_segment_of,
    part_names,
    split_parts,
)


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


def split_settings(split: Mapping[str, Any], min_size: int) -> SplitSettings:
    """The ``segment.split`` block as :class:`SplitSettings`; errors name the parameter."""
    darker = split.get("strand_darker", SplitSettings.strand_darker)
    if darker is not None and (isinstance(darker, bool) or not isinstance(darker, int | float) or not 0 <= darker < 1):
        raise ValueError(f"segment parameter 'split.strand_darker': expected null or a share in [0, 1), found {darker!r}")
    opaque = split.get("strand_min_opacity", SplitSettings.strand_min_opacity)
    if isinstance(opaque, bool) or not isinstance(opaque, int | float) or not 0 <= opaque < 1:
        raise ValueError(f"segment parameter 'split.strand_min_opacity': expected a share in [0, 1), found {opaque!r}")
    hair = dict(split.get("hair") or {})
    unknown = set(hair) - {"enabled", "min_shown", "darker", "never_in"}
    if unknown:
        raise ValueError(
            f"segment parameter 'split.hair': unknown key(s) {sorted(unknown)}; expected enabled, min_shown, darker, never_in"
        )
    shown = hair.get("min_shown", SplitSettings.hair_min_shown)
    if isinstance(shown, bool) or not isinstance(shown, int | float) or not 0 <= shown <= 1:
        raise ValueError(f"segment parameter 'split.hair.min_shown': expected a share in [0, 1], found {shown!r}")
    hair_darker = hair.get("darker", SplitSettings.hair_darker)
    if hair_darker is not None and (
        isinstance(hair_darker, bool) or not isinstance(hair_darker, int | float) or not 0 <= hair_darker < 1
    ):
        raise ValueError(f"segment parameter 'split.hair.darker': expected null or a share in [0, 1), found {hair_darker!r}")
    never_in = hair.get("never_in", SplitSettings.hair_never_in)
    if isinstance(never_in, str) or not all(isinstance(r, str) for r in never_in):
        raise ValueError(f"segment parameter 'split.hair.never_in': expected a list of region names, found {never_in!r}")
    fill = _fill_in_settings(dict(split.get("fill_in") or {}))
    return SplitSettings(
        tuple(split.get("parts", SplitSettings.parts)),
        min_size,
        None if darker is None else float(darker),
        float(opaque),
        hair=bool(hair.get("enabled", False)),
        hair_min_shown=float(shown),
        hair_darker=None if hair_darker is None else float(hair_darker),
        hair_never_in=tuple(never_in),
        **fill,
    )


def _fill_in_settings(fill: dict[str, Any]) -> dict[str, Any]:
    """The ``segment.split.fill_in`` block as SplitSettings' fill fields; errors name the parameter."""
    unknown = set(fill) - {"enabled", "parts", "coverage", "near"}
    if unknown:
        raise ValueError(
            f"segment parameter 'split.fill_in': unknown key(s) {sorted(unknown)}; expected enabled, parts, coverage, near"
        )
    enabled = fill.get("enabled", False)
    if not isinstance(enabled, bool):
        raise ValueError(f"segment parameter 'split.fill_in.enabled': expected true or false, found {enabled!r}")
    parts = fill.get("parts", [])
    if isinstance(parts, str) or not all(isinstance(p, str) for p in parts):
        raise ValueError(f"segment parameter 'split.fill_in.parts': expected a list of part names, found {parts!r}")
    coverage = fill.get("coverage", SplitSettings.fill_coverage)
    if isinstance(coverage, bool) or not isinstance(coverage, int | float) or not 0 < coverage < 1:
        raise ValueError(f"segment parameter 'split.fill_in.coverage': expected an alpha in (0, 1), found {coverage!r}")
    near = fill.get("near", SplitSettings.fill_near)
    if isinstance(near, bool) or not isinstance(near, int | float) or not near > 0:
        raise ValueError(f"segment parameter 'split.fill_in.near': expected a distance > 0 in metres, found {near!r}")
    return {"fill_parts": tuple(parts) if enabled else (), "fill_coverage": float(coverage), "fill_near": float(near)}


def grow_settings(grow: Mapping[str, Any]) -> HairSettings | None:
    """The ``segment.split.grow`` block as :class:`HairSettings` (None where off); errors name the parameter."""
    unknown = set(grow) - {"enabled", "contrast", "parts"}
    if unknown:
        raise ValueError(f"segment parameter 'split.grow': unknown key(s) {sorted(unknown)}; expected enabled, contrast, parts")
    enabled = grow.get("enabled", False)
    if not isinstance(enabled, bool):
        raise ValueError(f"segment parameter 'split.grow.enabled': expected true or false, found {enabled!r}")
    if not enabled:
        return None
    contrast = grow.get("contrast", HairSettings.contrast)
    if isinstance(contrast, bool) or not isinstance(contrast, int | float) or not contrast > 0:
        raise ValueError(f"segment parameter 'split.grow.contrast': expected CIELAB units > 0, found {contrast!r}")
    parts = grow.get("parts", HairSettings.parts)
    if isinstance(parts, str) or not all(isinstance(p, str) for p in parts):
        raise ValueError(f"segment parameter 'split.grow.parts': expected a list of part names, found {parts!r}")
    return HairSettings(contrast=float(contrast), parts=tuple(parts))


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


def needs_views(segment: Mapping[str, Any]) -> bool:
    """Whether grouping with these segment parameters needs ``shown`` (the hair rule, strands judged as seen)."""
    split = segment.get("split") or {}
    return bool(split.get("enabled")) and (bool((split.get("hair") or {}).get("enabled")) or split.get("strand_seen") is True)


def needs_face_views(segment: Mapping[str, Any]) -> bool:
    """Whether grouping with these segment parameters needs ``coverage_votes`` (the fill-in)."""
    split = segment.get("split") or {}
    return bool(split.get("enabled")) and (split.get("fill_in") or {}).get("enabled") is True


def group_segments(
    world: np.ndarray,
    channels: np.ndarray,
    segment: Mapping[str, Any],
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
    """Cluster as ``segment['dbscan']`` says, then split along ``regions`` (a region per Gaussian) where
    ``segment['split']['enabled']``; ``segment['semantic']`` maps regions to part names, ``colours`` (RGB per
    Gaussian) let strand parts keep only hair darker than the skin (``split.strand_darker``), ``opacity`` (0..1) only
    Gaussians opaque enough to be seen as hair (``split.strand_min_opacity``); ``shown`` (the largest share of each
    Gaussian a view round the head shows) lets the hair rule (``split.hair``) take the scalp's outside, and
    ``coverage_votes`` (:meth:`~faceparts_pipeline.render.visibility.AvatarViews.coverage_votes` of views of the
    face) lets ``split.fill_in``'s parts take what the renders show where they draw."""
    options = clustering_options(dict(segment["dbscan"]))
    result = cluster_channels(world, channels, **options, binding=binding, faces=faces, vertices=vertices)
    channel, cluster = result.channel, result.cluster
    split = segment.get("split") or {}
    if split.get("enabled", False):
        if regions is None:
            raise ValueError("segment parameter 'split.enabled': the split needs the avatar's regions (none given)")
        semantic = segment["semantic"]
        settings = split_settings(split, int(segment["dbscan"]["min_samples"]))
        seen = split.get("strand_seen", False)
        if not isinstance(seen, bool):
            raise ValueError(f"segment parameter 'split.strand_seen': expected true or false, found {seen!r}")
        if seen and opacity is not None and shown is not None:
            opacity = seen_opacity(opacity, shown, elongation, float(semantic.get("min_elongation", 2.0)))
        grow = grow_settings(dict(split.get("grow") or {}))
        growing = grow is not None and colours is not None and opacity is not None
        channel, cluster, named = split_parts(
            channel,
            cluster,
            part_names(regions, semantic["regions"]),
            set(semantic["strand_parts"]),
            settings,
            colours,
            opacity,
            elongation=elongation if growing else None,
            min_elongation=float(semantic.get("min_elongation", 2.0)),
        )
        if settings.hair and (np.asarray(regions).astype(str) == "scalp").any():
            named["hair"] = hair_segment_of(channel, cluster, regions)
            channel, cluster = hair_by_regions(channel, cluster, regions, settings, shown, colours, hair_segment=named["hair"])
        if growing:
            # the tails of a drooping mustache, where they seeded a beard: before it grows, and where growing joined them
            channel, cluster = tails_to_mustache(channel, cluster, named, world, grow)
            channel, cluster, unlike = extend_parts(channel, cluster, named, world, colours, opacity, shown, regions, grow)
            named = {p: key for p, key in named.items() if p not in unlike}
            channel, cluster = tails_to_mustache(channel, cluster, named, world, grow)
        if settings.fill_parts and coverage_votes is not None:
            channel, cluster = fill_by_footprint(
                channel, cluster, named, world, coverage_votes, settings, elongation, float(semantic.get("min_elongation", 2.0))
            )
        part = np.full(len(channel), "", dtype=object)
        for name, (c, k) in named.items():
            part[(channel == c) & (cluster == k)] = name
        noise = result.was_noise.astype(bool)
        return Grouping(channel, cluster, noise, dict(result.eps), options["method"], options["noise"], part, grow is not None)
    return Grouping(channel, cluster, result.was_noise.astype(bool), dict(result.eps), options["method"], options["noise"])
