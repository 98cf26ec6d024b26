"""Cut facial parts out of the segments along face regions (a departure from the paper).

On real heads a facial part touches others of its channel over the surface itself (brows run into
the hairline, a goatee into the sideburns), the lips are skin-coloured, and an eye spreads over
several channels (iris, sclera, lashes). Clustering inside a channel cannot cut those apart, but
the face regions (landmark-derived, or the rig's own) say where each part may lie. For every *split
part* (brows, eyes, lips, mustache, beard, clothing) the Gaussians of its region become one segment,
gathered from every segment and channel they were clustered into; strand parts (brows, beard,
mustache) only from channels other than the skin's, so the skin of a beardless chin stays skin.
What is left of each segment keeps its id.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from faceparts_pipeline.segment.cluster import NOISE

log = logging.getLogger(__name__)
SKIN = "skin"


@dataclass(frozen=True)
class SplitSettings:
    """Which parts are cut out along their regions, the smallest piece worth a segment, and what makes a skin channel."""

    parts: tuple[str, ...] = ("left_eyebrow", "right_eyebrow", "left_eye", "right_eye", "lips", "mustache", "beard", "clothing")
    min_size: int = 10  # Gaussians
    # given colours: a strand part takes only Gaussians darker than the skin by this share of its luminance
    # (hair is darker than the skin it grows on; None: no colour rule)
    strand_darker: float | None = 0.2
    # given opacities: a strand part takes only Gaussians at least this opaque (0: all). LAM heads draw ink lines and
    # the shading round brows and a goatee with faint dark Gaussians that a person does not see as hair
    strand_min_opacity: float = 0.0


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


def split_by_regions(
    channels: np.ndarray,
    clusters: np.ndarray,
    part_of_gaussian: np.ndarray,
    strand_parts: set[str],
    settings: SplitSettings,
    colours: np.ndarray | None = None,
    opacity: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """New ``(channel, cluster)`` per Gaussian: each split part's region becomes one segment of its own.

    ``part_of_gaussian`` is the part name each Gaussian's region maps to ('' where none). A part's segment
    is filed under the channel most of its Gaussians come from, with the next free cluster id there;
    dropped noise stays dropped. Given ``colours`` (RGB per Gaussian), strand parts keep only Gaussians
    darker than the skin (``settings.strand_darker``): a chin's skin in a non-skin channel stays skin. Given
    ``opacity`` (0..1 per Gaussian), they keep only those at least ``settings.strand_min_opacity`` opaque.
    """
    channels, clusters = np.asarray(channels).astype(np.int32), np.asarray(clusters).astype(np.int32)
    parts = np.asarray(part_of_gaussian, dtype=object)
    if len(parts) != len(channels):
        return channels.copy(), clusters.copy()
    skin = skin_channel(channels, parts)
    dark = _darker_than_skin(colours, parts, settings.strand_darker)
    out_channels, out_clusters = channels.copy(), clusters.copy()
    next_id = {int(c): int(clusters[channels == c].max(initial=NOISE)) + 1 for c in np.unique(channels)}
    for part in settings.parts:
        take = (parts == part) & (clusters != NOISE)
        if part in strand_parts and skin is not None:
            take &= channels != skin
        if part in strand_parts and dark is not None:
            take &= dark
        if part in strand_parts and opacity is not None and settings.strand_min_opacity > 0 and len(opacity) == len(parts):
            take &= np.asarray(opacity) >= settings.strand_min_opacity
        if take.sum() < settings.min_size:
            continue
        values, counts = np.unique(channels[take], return_counts=True)
        channel = int(values[np.argmax(counts)])
        out_channels[take], out_clusters[take] = channel, next_id[channel]
        next_id[channel] += 1
        sources = {int(v): int(c) for v, c in zip(values, counts, strict=True)}
        log.info("%d Gaussians in the %s region make one segment (from channels %s)", take.sum(), part, sources)
    return out_channels, out_clusters


def _darker_than_skin(colours: np.ndarray | None, parts: np.ndarray, share: float | None) -> np.ndarray | None:
    """Which Gaussians are darker than the skin's median luminance by ``share`` (None without colours or skin)."""
    if colours is None or share is None or len(colours) != len(parts) or not (parts == SKIN).any():
        return None
    luminance = np.asarray(colours, dtype=np.float64).mean(axis=1)
    return luminance < (1.0 - share) * float(np.median(luminance[parts == SKIN]))


def part_names(regions: np.ndarray | None, region_names: dict[str, str]) -> np.ndarray:
    """The part name each Gaussian's region maps to ('' where none maps, or the avatar has no regions)."""
    if regions is None:
        return np.empty(0, dtype=object)
    return np.array([region_names.get(str(r), "") for r in regions], dtype=object)
