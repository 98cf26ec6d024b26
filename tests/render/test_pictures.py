"""Contact sheets and animations: real renders of a tiny demo avatar."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from faceparts_pipeline.datasets import AnimationDataset, ImageDataset
from faceparts_pipeline.render.camera import orbit_camera, standard_views
from faceparts_pipeline.render.pictures import (
    PART_COLOURS,
    animation_frames,
    avatar_sheets,
    categorical_colours,
    contact_sheet,
    spread_timesteps,
)


def test_spread_timesteps():
    assert spread_timesteps(24, 4) == [0, 8, 15, 23]
    assert spread_timesteps(3, 10) == [0, 1, 2]
    with pytest.raises(ValueError):
        spread_timesteps(5, 0)


def test_contact_sheet_layout_and_legend():
    frames = [[np.full((40, 30, 3), 50 * (i + j), np.uint8) for j in range(3)] for i in range(2)]
    legend = {"beard": (1.0, 0.0, 0.0), "hair": (0.0, 1.0, 0.0)}
    sheet = contact_sheet(frames, ["t=0", "t=5"], ["a", "b", "c"], "title", legend)
    plain = contact_sheet(frames)
    assert sheet.width >= 90 and sheet.height > 80 + 12
    assert sheet.height > plain.height  # title, labels and legend take room
    pixels = np.asarray(sheet)
    assert (np.all(pixels == [255, 0, 0], axis=-1)).sum() > 20  # the beard swatch is drawn
    assert len(categorical_colours(25)) == 25 and categorical_colours(25)[0] == categorical_colours(25)[20]


def test_avatar_sheets_show_the_head_and_its_parts(tiny_avatar):
    cameras = standard_views(size=64)
    labels = tiny_avatar.ground_truth["part"].astype(str).to_numpy()
    sheet, parts = avatar_sheets(tiny_avatar.gaussians, tiny_avatar.rig, cameras, [0, 3], labels=labels, title="tiny")
    assert sheet.width == parts.width and parts.height > sheet.height  # same grid, plus a legend
    pixels = np.asarray(parts).reshape(-1, 3).astype(int)
    for part in ("hair", "beard", "clothing"):  # each part's colour shows up in the renders
        colour = np.array(PART_COLOURS[part]) * 255
        assert (np.abs(pixels - colour).max(axis=1) < 40).sum() > 30, part
    look = np.asarray(sheet)
    assert (look.reshape(-1, 3) < 250).any(axis=1).mean() > 0.1  # not an empty white page


def test_animation_follows_the_rig_and_round_trips_as_gif(tiny_avatar, tmp_path):
    frames = animation_frames(tiny_avatar.gaussians, tiny_avatar.rig, orbit_camera(25, 5, size=64), caption="tiny")
    assert len(frames) == tiny_avatar.rig.num_timesteps
    first = np.asarray(frames[0], float)
    assert max(np.abs(first - np.asarray(f, float)).mean() for f in frames[1:]) > 1.0  # the head moves
    gif = AnimationDataset(filepath=(tmp_path / "a.gif").as_posix(), fps=5)
    gif.save(frames)
    assert len(gif.load()) == len(frames)
    with Image.open(tmp_path / "a.gif") as image:
        assert image.n_frames == len(frames) and image.info["loop"] == 0
    png = ImageDataset(filepath=(tmp_path / "s.png").as_posix())
    png.save(frames[0])
    assert png.load().size == frames[0].size


def test_png_save_args_reach_pil(tmp_path):
    """``save_args`` are PIL's: compress_level 0 stores the pixels uncompressed, 9 squeezes them; both read back equal."""
    pixels = np.zeros((64, 64, 3), dtype=np.uint8)
    pixels[16:48, 16:48] = (200, 120, 40)
    image = Image.fromarray(pixels)
    sizes = {}
    for level in (0, 9):
        path = tmp_path / f"level{level}.png"
        ImageDataset(filepath=path.as_posix(), save_args={"compress_level": level}).save(image)
        sizes[level] = path.stat().st_size
        assert np.array_equal(np.asarray(ImageDataset(filepath=path.as_posix()).load().convert("RGB")), pixels)
    assert sizes[0] > 10 * sizes[9]
