"""A picture of an avatar's regions: every Gaussian in its region's colour, from four sides, with a legend."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline.regions.find import ORIGIN_RIG, REGIONS, RegionResult, gaussian_regions
from faceparts_pipeline.render.framing import framed_camera, head_frame
from faceparts_pipeline.render.pictures import avatar_splats, contact_sheet, label_colours
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.rig import Rig

# one colour per region; a left/right pair shares a hue in two shades
REGION_COLOURS: dict[str, tuple[float, float, float]] = {
    "scalp": (0.55, 0.27, 0.07),
    "forehead": (0.99, 0.85, 0.60),
    "left_brow": (0.85, 0.10, 0.10),
    "right_brow": (0.98, 0.55, 0.45),
    "left_eye": (0.10, 0.65, 0.20),
    "right_eye": (0.55, 0.90, 0.45),
    "nose": (0.95, 0.85, 0.10),
    "left_cheek": (0.95, 0.55, 0.75),
    "right_cheek": (0.75, 0.45, 0.90),
    "mustache_zone": (0.10, 0.75, 0.85),
    "lips": (0.80, 0.05, 0.45),
    "beard_zone": (0.35, 0.20, 0.60),
    "left_ear": (0.15, 0.35, 0.85),
    "right_ear": (0.50, 0.70, 1.00),
    "neck": (0.60, 0.60, 0.45),
    "clothing": (0.20, 0.20, 0.25),
    "skin": (0.92, 0.92, 0.90),
}
MIN_OPACITY = 0.6  # every Gaussian is drawn at least this opaque, so a region's colour is its own
MIN_DETACHED_SHARE = 0.02  # a row of Gaussians coloured by position when more than this share lies far from its face
PICTURE_VIEWS = {"front": (0.0, 0.0), "three_quarter": (40.0, 5.0), "side": (90.0, 0.0), "back": (180.0, 0.0)}


def regions_picture(
    table: pd.DataFrame, rig: Rig | None, result: RegionResult, size: int = 320, distance: float = 3.2, title: str = ""
) -> PILImage.Image:
    """Regions coloured on the neutral avatar (front, three-quarter, side, back), each Gaussian in its bound
    face's region; where the rig's own regions took priority, a row shows what the landmarks alone found,
    and where many Gaussians lie far from their face (LAM), a row shows those by their own position."""
    rig = rig if result.kind == "face" else None
    frame = head_frame(rig, table)
    cameras = [framed_camera(frame, yaw, pitch, distance, size) for yaw, pitch in PICTURE_VIEWS.values()]
    rows = [("regions", gaussian_regions(table, result))]
    if (result.origin == ORIGIN_RIG).any() and (result.landmark_labels != result.labels).any():
        rows.append(("landmarks only", gaussian_regions(table, replace(result, labels=result.landmark_labels))))
    if result.detached is not None and result.detached.mean() > MIN_DETACHED_SHARE:
        rows.append(("far ones by position", gaussian_regions(table, result, by_position=True)))
    timestep = rig.neutral_timestep if rig is not None else 0
    grid = []
    for _, labels in rows:
        splats = avatar_splats(table, rig, timestep, label_colours(labels, REGION_COLOURS))
        # faint Gaussians (LAM faces are 10-20% opaque) would let the colours behind them show through
        splats = replace(splats, opacities=splats.opacities.clamp(min=MIN_OPACITY))
        grid.append([render(splats, camera).to_uint8() for camera in cameras])
    present = [name for name in REGIONS if any((labels == name).any() for _, labels in rows)]
    source = "rig regions + landmarks" if (result.origin == ORIGIN_RIG).any() else "landmarks"
    heading = title or f"regions ({source}; MediaPipe views: {', '.join(result.views) or 'none'})"
    return contact_sheet(
        grid,
        [name for name, _ in rows] if len(rows) > 1 else [],
        list(PICTURE_VIEWS),
        heading,
        {n: REGION_COLOURS[n] for n in present},
    )
