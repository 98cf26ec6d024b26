"""The segment catalog: one row per segment (what, where, how big, which rig regions, a name),
and the segments' Gaussians in triangle-local form, ready to transplant.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.segment.cluster import NOISE
from faceparts_pipeline.segment.region_split import looks_like_strands, part_names, skin_channel

UNNAMED = "segment"  # the name of a segment that no region explains
SEGMENT_COLUMNS = [
    "segment_id",
    "avatar",
    "channel",
    "cluster",
    "name",
    "count",
    "centroid_x",
    "centroid_y",
    "centroid_z",
    "min_x",
    "min_y",
    "min_z",
    "max_x",
    "max_y",
    "max_z",
    "top_region",
    "top_region_fraction",
    "regions",
    "elongation",
]


def segment_key(channel: int, cluster: int) -> str:
    """Stable id of a segment inside one avatar: ``c<channel>_s<cluster>``."""
    return f"c{int(channel)}_s{int(cluster)}"


def elongation(table: pd.DataFrame) -> np.ndarray:
    """Largest over second-largest axis of each Gaussian (strands are >> 1, flat splats ~1)."""
    s = np.sort(np.exp(table[gt.SCALE].to_numpy(dtype=np.float64)), axis=1)
    return s[:, 2] / np.maximum(s[:, 1], 1e-12)


def semantic_name(
    region_fractions: dict[str, float], strand_like: bool, region_names: dict[str, str], strand_parts: set[str]
) -> str:
    """Name a segment after the region most of it lies on; strand parts must look like strands.

    Regions are tried from the most covered down; a strand region is passed over for a segment that
    does not look like strands. A segment that no region explains is named ``segment``, never guessed.
    """
    for region, _ in sorted(region_fractions.items(), key=lambda kv: -kv[1]):
        name = region_names.get(region)
        if name is None:
            continue
        if name in strand_parts and not strand_like:
            continue  # e.g. skin under the scalp: the next region explains it
        return name
    return UNNAMED


def build_catalog(
    local: pd.DataFrame,
    global_: pd.DataFrame,
    channels: np.ndarray,
    clusters: np.ndarray,
    regions: np.ndarray | None,
    region_names: dict[str, str],
    strand_parts: list[str],
    min_elongation: float,
    made_as: np.ndarray | None = None,
    hair_only_grown: bool = False,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Segments table and the segments' (local) Gaussians with ``segment_id``; noise is dropped.

    ``regions`` is the face region of every Gaussian (None: the avatar has none, every segment is ``segment``).
    ``made_as`` is the part each Gaussian's segment was made as ('' where clustering made it): such a segment keeps
    that name. With ``hair_only_grown`` (hair parts grown from their zones) no other segment is named a strand part.
    """
    avatar = local.attrs.get(gt.ATTR_AVATAR, "")
    keep = clusters != NOISE
    regions = None if regions is None else np.asarray(regions, dtype=object)
    parts = part_names(regions, region_names)
    skin = skin_channel(channels, parts) if regions is not None else None
    xyz = global_[gt.POSITION].to_numpy()
    stretch = elongation(global_)
    rows = []
    keys = np.array([segment_key(c, k) if k != NOISE else "" for c, k in zip(channels, clusters, strict=True)], dtype=object)
    for key in sorted(set(keys[keep]), key=lambda k: (int(k[1:].split("_")[0]), int(k.split("_s")[1]))):
        members = np.flatnonzero(keys == key)
        channel, cluster = int(channels[members[0]]), int(clusters[members[0]])
        fractions: dict[str, float] = {}
        if regions is not None:
            labels, counts = np.unique(regions[members].astype(str), return_counts=True)
            fractions = {str(lab) or "unassigned": float(c) / len(members) for lab, c in zip(labels, counts, strict=True)}
        top = max(fractions, key=fractions.get) if fractions else ""
        median_stretch = float(np.median(stretch[members]))
        strands = looks_like_strands(channel, stretch[members], skin, min_elongation)
        p = xyz[members]
        made = "" if made_as is None else str(made_as[members[0]])
        if made:
            name = made
        elif hair_only_grown:
            names = {r: n for r, n in region_names.items() if n not in strand_parts}
            name = semantic_name(fractions, strands, names, set(strand_parts))
        else:
            name = semantic_name(fractions, strands, region_names, set(strand_parts))
        rows.append(
            {
                "segment_id": key,
                "avatar": avatar,
                "channel": channel,
                "cluster": cluster,
                "name": name,
                "count": len(members),
                **dict(zip(["centroid_x", "centroid_y", "centroid_z"], p.mean(axis=0).tolist(), strict=True)),
                **dict(zip(["min_x", "min_y", "min_z"], p.min(axis=0).tolist(), strict=True)),
                **dict(zip(["max_x", "max_y", "max_z"], p.max(axis=0).tolist(), strict=True)),
                "top_region": top,
                "top_region_fraction": fractions.get(top, 0.0),
                "regions": json.dumps(dict(sorted(fractions.items(), key=lambda kv: -kv[1]))),
                "elongation": median_stretch,
            }
        )
    segments = pd.DataFrame(rows, columns=SEGMENT_COLUMNS)
    segments = segments.astype({"channel": "int32", "cluster": "int32", "count": "int64"})
    gaussians = local[keep].copy()
    gaussians.insert(0, "segment_id", keys[keep].astype(str))
    gaussians.attrs = dict(local.attrs)
    return segments, gaussians.reset_index(drop=True)


def gaussian_names(channels: np.ndarray, clusters: np.ndarray, segments: pd.DataFrame) -> np.ndarray:
    """The name of every Gaussian's segment ('' for dropped noise): what ``swap --segments <name>`` takes it as."""
    name_of = dict(zip(segments["segment_id"], segments["name"], strict=True))
    return np.array(
        [name_of.get(segment_key(c, k), "") if k != NOISE else "" for c, k in zip(channels, clusters, strict=True)], dtype=object
    )


def segment_table(gaussians: pd.DataFrame, segment_id: str) -> pd.DataFrame:
    """One segment's Gaussians as an ordinary Gaussian table (the ``segment_id`` column dropped)."""
    if segment_id not in set(gaussians["segment_id"]):
        raise KeyError(f"segment '{segment_id}' not found; known: {sorted(set(gaussians['segment_id']))}")
    table = gaussians[gaussians["segment_id"] == segment_id].drop(columns="segment_id").reset_index(drop=True)
    table.attrs = dict(gaussians.attrs)
    return table


def segments_table(gaussians: pd.DataFrame, segment_ids: list[str], source: str) -> pd.DataFrame:
    """Several segments of avatar ``source`` as one Gaussian table, ready to transfer."""
    parts = [segment_table(gaussians, sid) for sid in segment_ids]
    table = pd.concat(parts, ignore_index=True)
    table.attrs = {**gaussians.attrs, gt.ATTR_AVATAR: source, gt.ATTR_SH_DEGREE: gt.sh_degree_of(parts[0])}
    return table
