"""The catalogue's contact sheet and summary: one captioned row per style, a front and a three-quarter view per head."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.parameters import code_only, setting
from faceparts_pipeline.render.framing import framed_views, head_frame
from faceparts_pipeline.render.pictures import avatar_splats, contact_sheet
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.rig import Rig


@dataclass(frozen=True)
class SheetSettings:
    """``testbed.sheet``: one front and one three-quarter render per variant (the project's CPU renderer)."""

    image_size: int = setting(256, ge=1)
    distance: float = setting(2.0, gt=0)  # head sizes from the head's centre
    views: dict[str, tuple[float, float]] = setting(
        {"front": (0.0, -5.0), "three_quarter": (35.0, -10.0)}, check=bool, expected="{name: [yaw, pitch]}, at least one"
    )
    # aimed this many head sizes below the head's centre, so a beard that runs down the throat is in the picture
    lower: float = code_only(0.12)


def variant_views(table: pd.DataFrame, rig: Rig | None, settings: SheetSettings) -> list[np.ndarray]:
    """The neutral head from the sheet's views, framed on the head's own frame, as uint8 RGB."""
    rigged = gt.BINDING in table.columns and rig is not None
    frame = head_frame(rig if rigged else None, table)
    frame = replace(frame, centre=frame.centre - settings.lower * frame.size * frame.up)
    cameras = framed_views(frame, settings.views, settings.image_size, settings.distance)
    splats = avatar_splats(table, rig if rigged else None, rig.neutral_timestep if rigged else 0)
    return [render(splats, camera).to_uint8() for camera in cameras.values()]


def catalogue_sheet(cards: Sequence[Mapping[str, Any]], heads: Sequence[str], views: Sequence[str], title: str) -> PILImage.Image:
    """Rows of styles (as listed, the heads as they are first) x columns of heads x views; a blank tile where a
    head lacks a style."""
    rows: list[str] = []
    for card in cards:
        if card["row"] not in rows:
            rows.append(card["row"])
    by_cell = {(card["row"], card["head"]): card["images"] for card in cards}
    blank = np.full_like(cards[0]["images"][0], 255)
    grid = [[image for head in heads for image in by_cell.get((row, head), [blank] * len(views))] for row in rows]
    columns = [f"{head} {view}" for head in heads for view in views]
    return contact_sheet(grid, rows, columns, title)
