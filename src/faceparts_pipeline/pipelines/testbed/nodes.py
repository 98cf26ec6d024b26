"""Thin nodes over :mod:`faceparts_pipeline.testbed`."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.testbed import find_face_landmarks, grow_styles, parse_variant, variant_name, variant_seed
from faceparts_pipeline.testbed.grow import truth_labels
from faceparts_pipeline.testbed.settings import testbed_settings
from faceparts_pipeline.testbed.sheet import catalogue_sheet, variant_views

log = logging.getLogger(__name__)
AS_IS = "(as it is)"


def face_landmarks(point_cloud: pd.DataFrame, rig: Rig | None) -> pd.DataFrame:
    """The head's 478 MediaPipe landmarks on its neutral mesh, one row each (``landmark``, ``x``, ``y``, ``z``)."""
    points = find_face_landmarks(point_cloud, rig)
    log.info(
        "testbed: %s: %d of 478 landmarks lifted onto the head",
        point_cloud.attrs.get(gt.ATTR_AVATAR),
        np.isfinite(points).all(axis=1).sum(),
    )
    return pd.DataFrame(
        {"landmark": np.arange(len(points), dtype=np.int32), "x": points[:, 0], "y": points[:, 1], "z": points[:, 2]}
    )


def grow_variant(
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    ground_truth: pd.DataFrame,
    landmarks: pd.DataFrame,
    params: dict[str, Any],
    *,
    head: str,
    spec: str,
) -> tuple[pd.DataFrame, Rig | None, pd.DataFrame, dict[str, Any]]:
    """One catalogue variant of one head: its Gaussians, rig (the head's own), truth and a card for the sheet."""
    styles, colour = parse_variant(spec)
    style_name = "+".join(s.name for s in styles)
    name = variant_name(head, styles, colour)
    colour = colour or styles[0].colour
    settings = testbed_settings(params)
    seed = settings.seed
    points = landmarks.sort_values("landmark")[["x", "y", "z"]].to_numpy(np.float64)
    seeds = [variant_seed(seed, head, s.name, colour) for s in styles]
    grown = grow_styles(point_cloud, rig, ground_truth, points, styles, colour, seeds)
    table = gt.with_attrs(grown.table, grown.table, **{gt.ATTR_AVATAR: name})
    log.info("testbed: %s: %d Gaussians changed, labelled %s", name, int(grown.changed.sum()), grown.counts)
    card = {
        "variant": name,
        "head": head,
        "style": style_name,
        "kind": "+".join(s.kind for s in styles),
        "colour": colour if any(s.kind not in ("bald", "clean_shaven") for s in styles) else None,
        "seed": seed,
        "changed": int(grown.changed.sum()),
        "labelled": grown.counts,
        "parts": {k: int(v) for k, v in grown.truth["part"].value_counts().sort_index().items()},
        "row": spec,
        "images": variant_views(table, rig, settings.sheet),
    }
    return table, rig, grown.truth, card


def head_card(
    point_cloud: pd.DataFrame, rig: Rig | None, ground_truth: pd.DataFrame, params: dict[str, Any], *, head: str
) -> dict[str, Any]:
    """The head as it is, for the sheet's first row."""
    labels = truth_labels(ground_truth, len(point_cloud), f"{head}.ground_truth")
    parts = pd.Series(labels, dtype=object).value_counts().sort_index()
    return {
        "variant": head,
        "head": head,
        "row": AS_IS,
        "parts": {str(k): int(v) for k, v in parts.items()},
        "images": variant_views(point_cloud, rig, testbed_settings(params).sheet),
    }


def draw_catalogue(params: dict[str, Any], *cards: dict[str, Any]) -> tuple[PILImage.Image, dict[str, Any]]:
    """The contact sheet of every variant and the catalogue's summary (variant -> head, style, colour, seed, counts)."""
    heads = list(dict.fromkeys(card["head"] for card in cards))
    settings = testbed_settings(params)
    sheet = catalogue_sheet(cards, heads, list(settings.sheet.views), f"testbed: facial-hair catalogue, seed {settings.seed}")
    summary = {
        "seed": settings.seed,
        "heads": {c["head"]: {"parts": c["parts"]} for c in cards if c["row"] == AS_IS},
        "variants": {
            c["variant"]: {k: v for k, v in c.items() if k not in ("images", "row", "variant")}
            for c in cards
            if c["row"] != AS_IS
        },
    }
    return sheet, summary
