"""The per-avatar catalog entries that the swap and evaluate nodes read, as one flat input list.

A Kedro node takes a fixed list of inputs, so a node over every configured avatar receives their
datasets flattened in a known order; :func:`unpack_avatars` regroups them by avatar.
"""

from __future__ import annotations

from typing import Any

AVATAR_INPUTS = ("point_cloud", "rig", "regions", "segments", "segment_gaussians")


def avatar_inputs(avatar_ids: list[str]) -> list[str]:
    """Catalog names a node reads for the configured avatars, in :func:`unpack_avatars` order."""
    return [f"{a}.{d}" for a in avatar_ids for d in AVATAR_INPUTS]


def unpack_avatars(avatar_ids: list[str], data: tuple) -> dict[str, dict[str, Any]]:
    """Regroup the flat inputs of :func:`avatar_inputs` as ``{avatar: {dataset: value}}``."""
    it = iter(data)
    return {a: {d: next(it) for d in AVATAR_INPUTS} for a in avatar_ids}
