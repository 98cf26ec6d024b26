"""The viewer in a real browser: headless Chromium (software WebGL) on a viewer started on a free port.

Screenshots are compared where the avatar's Gaussians project with the browser's own camera (read
back from viser): (a) the head is drawn where its centre projects, (b) hiding a segment through its
GUI dropdown changes the picture only around that segment, (c) a live transfer preview shows the
moved part on the target, and saving it writes the swap pipeline's versioned outputs.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from faceparts_pipeline.viewer import start
from faceparts_pipeline.viewer.browser import BrowserUnavailable, chromium_page, open_viewer, select_option, settled, wait_for
from tests.viewer.conftest import free_port

WIDTH, HEIGHT = 1280, 800
CANVAS = (slice(0, 740), slice(0, 860))  # left of the GUI panel, above the axes gizmo
CHANGED = 40  # per-channel difference that counts as a changed pixel
SHOTS = os.environ.get("VIEWER_SCREENSHOTS")  # a folder to keep the screenshots in (the README's come from here)


def project_points(client, points: np.ndarray) -> np.ndarray:
    """Pixel coordinates ``(N, 2)`` of display-frame points with the client's camera (OpenCV convention)."""
    cam = client.camera
    w, x, y, z = cam.wxyz
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    local = (np.asarray(points, np.float64) - cam.position) @ rot  # world -> camera
    focal = 0.5 * HEIGHT / np.tan(0.5 * cam.fov)
    return np.stack([focal * local[:, 0] / local[:, 2] + WIDTH / 2, focal * local[:, 1] / local[:, 2] + HEIGHT / 2], axis=1)


def box_mask(pixels: np.ndarray, margin: int = 12) -> np.ndarray:
    """A mask of the pixels' bounding box (plus a margin for the splats' extent)."""
    mask = np.zeros((HEIGHT, WIDTH), dtype=bool)
    (c0, r0), (c1, r1) = np.floor(pixels.min(axis=0)).astype(int) - margin, np.ceil(pixels.max(axis=0)).astype(int) + margin
    mask[max(r0, 0) : max(r1, 0), max(c0, 0) : max(c1, 0)] = True
    return mask


def changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.zeros((HEIGHT, WIDTH), dtype=bool)
    out[CANVAS] = (np.abs(a.astype(int) - b.astype(int)).max(axis=2) > CHANGED)[CANVAS]
    return out


def keep(name: str, image: np.ndarray) -> None:
    if SHOTS:
        Path(SHOTS).mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(Path(SHOTS) / f"{name}.png")


def test_the_viewer_draws_hides_and_previews_a_transfer_in_chromium(in_viewer_project):
    project = in_viewer_project
    port = free_port()
    server, app = start(project, "127.0.0.1", port, avatar="tiny_01")
    try:
        try:
            browser = chromium_page(WIDTH, HEIGHT)
            page = browser.__enter__()
        except BrowserUnavailable as exc:
            pytest.fail(f"the browser test needs headless Chromium: {exc}")
        try:
            open_viewer(page, f"http://127.0.0.1:{port}")
            first = settled(page, CANVAS)
            keep("viewer_avatar", first)
            client = next(iter(server.get_clients().values()))

            # (a) the head is drawn where its centre projects; the canvas corner is background
            background = first[5, 5].astype(int)
            centre = project_points(client, np.zeros((1, 3)))[0].round().astype(int)
            around = first[centre[1] - 20 : centre[1] + 20, centre[0] - 20 : centre[0] + 20].astype(int)
            assert (np.abs(around - background).max(axis=2) > CHANGED).mean() > 0.9, "no head at the projected head centre"
            shown = app.view.shown
            head = box_mask(project_points(client, app.view.arrays(shown, app.view.timestep).centers), margin=4)
            drawn = np.abs(first.astype(int) - background).max(axis=2) > CHANGED
            assert drawn[head].mean() > 0.3 and drawn[CANVAS][~head[CANVAS]].mean() < 0.02

            # (b) hiding the clothing segment through its GUI dropdown changes the picture there only
            clothing = next(g for g in shown.groups if g.name == "clothing")
            select_option(page, f"{clothing.name} {clothing.key}", "hidden")
            wait_for(lambda: shown.modes[clothing.key] == "hidden", timeout_s=60)  # the GUI event reached the server
            hidden = settled(page, CANVAS)
            keep("viewer_segment_hidden", hidden)
            assert shown.modes[clothing.key] == "hidden"
            diff = changed(first, hidden)
            where = box_mask(project_points(client, app.view.arrays(shown, app.view.timestep).subset(clothing.index).centers))
            assert diff.sum() > 500, f"hiding {clothing.key} changed only {diff.sum()} pixels"
            assert diff[where].sum() / diff.sum() > 0.95, "hiding the clothing changed pixels away from it"
            select_option(page, f"{clothing.name} {clothing.key}", "shown")

            # (c) a live transfer preview of tiny_00's beard on the beardless tiny_01
            select_option(page, "Source", "tiny_00")
            select_option(page, "Target", "tiny_01")
            restored = settled(page, CANVAS)
            page.get_by_label("beard", exact=True).first.check()
            page.get_by_label("Live preview", exact=True).first.check()
            wait_for(lambda: app.view.shown.key.startswith("preview:"), timeout_s=120)
            preview = settled(page, CANVAS)
            keep("viewer_transfer_preview", preview)
            assert app.preview is not None and app.view.shown.key.startswith("preview:tiny_00__beard__tiny_01")
            moved = app.view.shown.groups[1]
            assert moved.key == "transferred" and moved.count == app.preview.summary["transferred"] > 100
            diff = changed(restored, preview)
            merged = app.view.arrays(app.view.shown, app.view.timestep)
            where = box_mask(project_points(client, merged.subset(moved.index).centers))
            assert diff.sum() > 300, f"the preview changed only {diff.sum()} pixels"
            assert diff[where].sum() / diff.sum() > 0.9, "the preview changed pixels away from the transferred beard"
            assert "swap.segments=beard" in app.transfer_md.content and "faceparts-pipeline swap" in app.transfer_md.content

            # saving runs the swap pipeline: versioned model outputs and their pictures
            page.get_by_role("button", name="Save transfer").click()
            wait_for(lambda: app.saving is not None, timeout_s=60)  # the click reached the server
            app.saving.join(timeout=300)
            name = "tiny_00__beard__tiny_01"
            (version,) = [p.name for p in (project / "data" / "07_model_output" / "swaps" / name / "point_cloud.ply").iterdir()]
            assert (project / "data" / "08_reporting" / "swaps" / name / version / "before_after.png").exists()
            assert f"swap_{name}" in app.avatar_dd.options and "Saved" in app.status_md.content
        finally:
            browser.__exit__(None, None, None)
    finally:
        server.stop()
