"""Segments from channels: clustering inside each channel, then (optionally) parts cut out along face regions.

One function for the segment and sweep pipelines, so a sweep cell is exactly what ``kedro run
--pipeline=segment`` would produce with that cell's settings.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from faceparts_pipeline.segment.cluster import cluster_channels, clustering_options
from faceparts_pipeline.segment.region_split import SplitSettings, part_names, split_by_regions


@dataclass(frozen=True)
class Grouping:
    """Every Gaussian's filed channel and segment id within it (-1: dropped noise), and what clustering saw."""

    channel: np.ndarray
    cluster: np.ndarray
    was_noise: np.ndarray  # noise before attachment / keeping
    eps: dict[int, float]  # the eps each channel was clustered with (NaN where none applies)
    method: str
    noise: str


def split_settings(split: Mapping[str, Any], min_size: int) -> SplitSettings:
    """The ``segment.split`` block as :class:`SplitSettings`; errors name the parameter."""
    darker = split.get("strand_darker", SplitSettings.strand_darker)
    if darker is not None and (isinstance(darker, bool) or not isinstance(darker, int | float) or not 0 <= darker < 1):
        raise ValueError(f"segment parameter 'split.strand_darker': expected null or a share in [0, 1), found {darker!r}")
    opaque = split.get("strand_min_opacity", SplitSettings.strand_min_opacity)
    if isinstance(opaque, bool) or not isinstance(opaque, int | float) or not 0 <= opaque < 1:
        raise ValueError(f"segment parameter 'split.strand_min_opacity': expected a share in [0, 1), found {opaque!r}")
    return SplitSettings(
        tuple(split.get("parts", SplitSettings.parts)), min_size, None if darker is None else float(darker), float(opaque)
    )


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
) -> Grouping:
    """Cluster as ``segment['dbscan']`` says, then split along ``regions`` (a region per Gaussian) where
    ``segment['split']['enabled']``; ``segment['semantic']`` maps regions to part names, ``colours`` (RGB per
    Gaussian) let strand parts keep only hair darker than the skin (``split.strand_darker``), ``opacity`` (0..1) only
    Gaussians opaque enough to be seen as hair (``split.strand_min_opacity``)."""
    options = clustering_options(dict(segment["dbscan"]))
    result = cluster_channels(world, channels, **options, binding=binding, faces=faces, vertices=vertices)
    channel, cluster = result.channel, result.cluster
    split = segment.get("split") or {}
    if split.get("enabled", False):
        if regions is None:
            raise ValueError("segment parameter 'split.enabled': the split needs the avatar's regions (none given)")
        semantic = segment["semantic"]
        channel, cluster = split_by_regions(
            channel,
            cluster,
            part_names(regions, semantic["regions"]),
            set(semantic["strand_parts"]),
            split_settings(split, int(segment["dbscan"]["min_samples"])),
            colours,
            opacity,
        )
    return Grouping(channel, cluster, result.was_noise.astype(bool), dict(result.eps), options["method"], options["noise"])
