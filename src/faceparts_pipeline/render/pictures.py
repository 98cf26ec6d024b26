"""Contact sheets and animations of avatars: what users look at instead of tables of Gaussians.

``contact_sheet`` lays out rendered frames in a labelled grid with an optional colour legend; the
segment, swap and evaluate stages call it with Gaussians coloured by channel, by segment, or
before / after a transfer.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd
from PIL import Image as PILImage
from PIL import ImageDraw, ImageFont
from tqdm.auto import tqdm

from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.camera import Camera
from faceparts_pipeline.render.framing import framed_camera, head_frame
from faceparts_pipeline.render.renderer import render
from faceparts_pipeline.render.splats import Splats, splats_from_table
from faceparts_pipeline.rig import Rig

PART_COLOURS: dict[str, tuple[float, float, float]] = {
    "skin": (0.93, 0.80, 0.68),
    "hair": (0.55, 0.27, 0.07),
    "clothing": (0.25, 0.45, 0.85),
    "left_eyebrow": (0.85, 0.10, 0.10),
    "right_eyebrow": (0.95, 0.55, 0.10),
    "left_eye": (0.10, 0.75, 0.20),
    "right_eye": (0.05, 0.55, 0.55),
    "lips": (0.90, 0.30, 0.65),
    "beard": (0.35, 0.10, 0.55),
    "mustache": (0.95, 0.85, 0.10),
}
# 20 well-separated colours (the "tab20" qualitative palette) for channels and segments
_TAB20 = [
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#7f7f7f",
    "#bcbd22",
    "#17becf",
    "#aec7e8",
    "#ffbb78",
    "#98df8a",
    "#ff9896",
    "#c5b0d5",
    "#c49c94",
    "#f7b6d2",
    "#c7c7c7",
    "#dbdb8d",
    "#9edae5",
]


def categorical_colours(n: int) -> list[tuple[float, float, float]]:
    """``n`` distinct colours (cycling after 20)."""
    return [tuple(int(h[i : i + 2], 16) / 255 for i in (1, 3, 5)) for h in (_TAB20[k % 20] for k in range(n))]


def label_colours(labels: Sequence[str] | np.ndarray, palette: dict[str, tuple[float, float, float]]) -> np.ndarray:
    """Per-Gaussian RGB for string labels; unknown labels are grey."""
    labels = np.asarray(labels, dtype=object)
    rgb = np.full((len(labels), 3), 0.6, dtype=np.float32)
    for name, colour in palette.items():
        rgb[labels == name] = colour
    return rgb


def avatar_splats(table: pd.DataFrame, rig: Rig | None, timestep: int, colours: np.ndarray | None = None) -> Splats:
    """The avatar's Gaussians in world space at ``timestep``, optionally in flat per-Gaussian colours."""
    splats = splats_from_table(globalize(table, rig, timestep))
    return splats if colours is None else splats.with_colours(colours)


def render_grid(
    splats_at: Callable[[int], Splats],
    timesteps: Sequence[int],
    cameras: Sequence[Camera],
    background: tuple[float, float, float] = (1.0, 1.0, 1.0),
    desc: str = "rendering",
) -> list[list[np.ndarray]]:
    """Rows of timesteps x columns of cameras, as uint8 frames; one progress bar for the batch."""
    grid: list[list[np.ndarray]] = []
    with tqdm(total=len(timesteps) * len(cameras), desc=desc, unit="frame", leave=False) as bar:
        for t in timesteps:
            splats = splats_at(t)
            row = []
            for camera in cameras:
                row.append(render(splats, camera, background).to_uint8())
                bar.update()
            grid.append(row)
    return grid


def _font(size: int) -> ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def contact_sheet(
    grid: Sequence[Sequence[np.ndarray]],
    row_labels: Sequence[str] = (),
    col_labels: Sequence[str] = (),
    title: str = "",
    legend: dict[str, tuple[float, float, float]] | None = None,
) -> PILImage.Image:
    """A labelled grid of frames, with a title and an optional legend of colour swatches."""
    h, w = grid[0][0].shape[:2]
    font_size = max(12, h // 18)
    font = _font(font_size)
    pad = font_size // 2
    left = (max((len(s) for s in row_labels), default=0) * font_size * 6) // 10 + pad * 2 if row_labels else pad
    top = (font_size + pad) * (1 + bool(col_labels)) + pad if title or col_labels else pad
    legend_items = list((legend or {}).items())
    legend_h = 0
    # a legend column fits its longest name (at least the former fixed 10 font sizes)
    column = max([font_size * 10] + [font_size * 2 + int(font.getlength(name)) for name, _ in legend_items])
    if legend_items:
        per_row = max(1, (left + w * len(grid[0])) // column)
        legend_h = ((len(legend_items) + per_row - 1) // per_row) * (font_size + pad) + pad
    sheet = PILImage.new("RGB", (left + w * len(grid[0]) + pad, top + h * len(grid) + legend_h + pad), "white")
    draw = ImageDraw.Draw(sheet)
    if title:
        draw.text((pad, pad), title, fill="black", font=font)
    for j, label in enumerate(col_labels):
        draw.text((left + j * w + w // 2, top - pad), label, fill="black", font=font, anchor="ms")
    for i, row in enumerate(grid):
        if i < len(row_labels):
            draw.text((pad, top + i * h + h // 2), row_labels[i], fill="black", font=font, anchor="lm")
        for j, frame in enumerate(row):
            sheet.paste(PILImage.fromarray(frame), (left + j * w, top + i * h))
    if legend_items:
        x, y = pad, top + h * len(grid) + pad
        for name, colour in legend_items:
            if x + column > sheet.width:
                x, y = pad, y + font_size + pad
            swatch = tuple(int(round(255 * c)) for c in colour)
            draw.rectangle([x, y, x + font_size, y + font_size], fill=swatch, outline="black")
            draw.text((x + font_size + pad // 2, y + font_size // 2), name, fill="black", font=font, anchor="lm")
            x += column
    return sheet


def animation_frames(
    table: pd.DataFrame,
    rig: Rig,
    camera: Camera | None = None,
    timesteps: Sequence[int] | None = None,
    caption: str = "",
    background: tuple[float, float, float] = (1.0, 1.0, 1.0),
) -> list[PILImage.Image]:
    """One frame per rig timestep (default all), each captioned with its timestep."""
    camera = camera or framed_camera(head_frame(rig, table), 25.0, 5.0, size=256)
    timesteps = list(range(rig.num_timesteps)) if timesteps is None else list(timesteps)
    grid = render_grid(
        lambda t: avatar_splats(table, rig, t), timesteps, [camera], background, desc=f"{caption} animation".strip()
    )
    frames = []
    font = _font(max(10, camera.height // 20))
    for t, (frame,) in zip(timesteps, grid, strict=True):
        image = PILImage.fromarray(frame)
        ImageDraw.Draw(image).text((6, 4), f"{caption} t={t}".strip(), fill="black", font=font)
        frames.append(image)
    return frames


def spread_timesteps(num_timesteps: int, count: int) -> list[int]:
    """``count`` timesteps spread evenly over a rig's sequence (always including the first and last)."""
    if count < 1:
        raise ValueError(f"expected at least one timestep to show, found {count}")
    return sorted({int(round(t)) for t in np.linspace(0, num_timesteps - 1, min(count, num_timesteps))})


def avatar_sheets(
    table: pd.DataFrame,
    rig: Rig | None,
    cameras: dict[str, Camera],
    timesteps: Sequence[int],
    labels: Sequence[str] | None = None,
    palette: dict[str, tuple[float, float, float]] | None = None,
    title: str = "",
) -> tuple[PILImage.Image, PILImage.Image | None]:
    """An avatar's contact sheet (views x timesteps) and, given labels, the same coloured by label."""
    names, cams = list(cameras), list(cameras.values())
    rows = [f"t={t}" for t in timesteps]
    look = render_grid(lambda t: avatar_splats(table, rig, t), timesteps, cams, desc=f"{title} sheet".strip())
    sheet = contact_sheet(look, rows, names, title)
    if labels is None:
        return sheet, None
    palette = palette or PART_COLOURS
    present = [name for name in palette if name in set(np.asarray(labels, dtype=object))]
    colours = label_colours(labels, palette)
    coloured = render_grid(lambda t: avatar_splats(table, rig, t, colours), timesteps, cams, desc=f"{title} labels".strip())
    return sheet, contact_sheet(coloured, rows, names, f"{title} by part".strip(), {n: palette[n] for n in present})
