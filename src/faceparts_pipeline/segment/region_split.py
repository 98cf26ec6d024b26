"""Split segments where they straddle face regions (a departure from the paper).

On real heads a facial part can touch another of its channel over the surface itself: the brows
run into the hairline, a goatee into the sideburns, and the lips are skin-coloured. Clustering
inside a channel cannot cut those apart, but the face regions (landmark-derived, or the rig's own)
say where each part may lie. A segment that covers the region of a *split part* (brow, eye, lips,
mustache zone, beard zone) with enough of its Gaussians gives those Gaussians a segment of their
own; a strand part (brows, beard, mustache) is split off only where its Gaussians look like
strands, so beardless skin in the beard zone stays skin.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from faceparts_pipeline.segment.cluster import NOISE

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SplitSettings:
    """Which parts are cut out of the segments that straddle them, and how much of a segment it takes."""

    parts: tuple[str, ...] = ("left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips", "mustache", "beard")
    min_fraction: float = 0.02  # of the segment
    min_size: int = 10  # Gaussians


def skin_channel(channels: np.ndarray, part_of_gaussian: np.ndarray, skin: str = "skin") -> int | None:
    """The channel holding most of the Gaussians on skin regions (forehead, cheeks, nose, neck), if any lie there."""
    on_skin = np.asarray(part_of_gaussian, dtype=object) == skin
    if not on_skin.any():
        return None
    values, counts = np.unique(np.asarray(channels)[on_skin], return_counts=True)
    return int(values[np.argmax(counts)])


def looks_like_strands(channel: int, elongation: np.ndarray, skin: int | None, min_elongation: float) -> bool:
    """Whether Gaussians may form a strand part (hair, brows, beard): elongated, or in another channel than the skin.

    Procedural strands are long thin splats; on real captures a brow or a goatee is no more elongated
    than skin, but the bottleneck gives it another channel than the skin around it.
    """
    elongated = len(elongation) > 0 and float(np.median(elongation)) >= min_elongation
    return elongated or (skin is not None and channel != skin)


def split_by_regions(
    channels: np.ndarray,
    clusters: np.ndarray,
    part_of_gaussian: np.ndarray,
    elongation: np.ndarray,
    strand_parts: set[str],
    min_elongation: float,
    settings: SplitSettings,
) -> np.ndarray:
    """New cluster ids: each segment's Gaussians that lie in a split part's region become a segment of their own.

    ``part_of_gaussian`` is the part name each Gaussian's region maps to ('' where none). A strand part is
    split off only where :func:`looks_like_strands`. Cluster ids stay per channel; new ones follow the largest.
    """
    channels, clusters = np.asarray(channels), np.asarray(clusters).copy()
    parts = np.asarray(part_of_gaussian, dtype=object)
    skin = skin_channel(channels, parts)
    result = clusters.copy()
    for channel in np.unique(channels):
        in_channel = channels == channel
        next_id = int(clusters[in_channel].max(initial=NOISE)) + 1
        for cluster in np.unique(clusters[in_channel & (clusters != NOISE)]):
            members = np.flatnonzero(in_channel & (clusters == cluster))
            for part in settings.parts:
                piece = members[parts[members] == part]
                if part in strand_parts and not looks_like_strands(int(channel), elongation[piece], skin, min_elongation):
                    continue
                if len(piece) < settings.min_size or len(piece) < settings.min_fraction * len(members):
                    continue
                if len(piece) == int((result[members] == cluster).sum()):
                    continue  # the whole (remaining) segment is that part already
                result[piece] = next_id
                log.info("channel %d segment %d: %d Gaussians in the %s region split off", channel, cluster, len(piece), part)
                next_id += 1
    return result.astype(np.int32)


def gaussian_parts(binding: np.ndarray | None, rig, region_names: dict[str, str]) -> np.ndarray:
    """The part name the region of each Gaussian's bound face maps to ('' where none, or without regions)."""
    if binding is None or rig is None or not rig.regions:
        return np.full(0 if binding is None else len(binding), "", dtype=object)
    face_parts = np.array([region_names.get(r, "") for r in rig.face_region_labels()], dtype=object)
    return face_parts[np.asarray(binding, dtype=np.int64)]
