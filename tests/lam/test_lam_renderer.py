"""The exported archive in the real client: LAM's own web renderer (npm ``gaussian-splat-renderer-for-lam``, pinned in
``js/``) on headless Chromium with software WebGL, driven by Playwright.

p2-1's goatee moved onto nyx and written with :func:`write_lam` is loaded next to the unedited ``lam_nyx.zip``
(one page load each, ~15 s each with SwiftShader; ~1 min in all), each pictured at rest and with ``jawOpen`` = 1:
the edited head differs from the unedited one where the goatee's Gaussians project, and that difference moves
down with the jaw. ``LAM_SCREENSHOTS=<folder>`` keeps the pictures (docs/images/ holds them). Skipped without
Node.js or without the real heads, each saying why.
"""

from __future__ import annotations

import functools
import http.server
import os
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from faceparts_pipeline.lam.export import write_lam
from faceparts_pipeline.swap.transfer import merge_segment
from faceparts_pipeline.viewer.browser import BrowserUnavailable, chromium_page, screenshot
from tests.js_tools import package_file
from tests.lam.conftest import realdata_path

PAGE = Path(__file__).with_name("lam_renderer_page.html")
MODULE = "gaussian-splat-renderer-for-lam/build/gaussian-splat-renderer-for-lam.module.js"
GROUND_TRUTH = Path(__file__).resolve().parents[2] / "ground_truth" / "real_heads" / "lam_p2-1.parquet"
SIZE = 512
CHANGED = 40  # per-channel difference that counts as a changed pixel
LOAD_TIMEOUT_MS = 300_000
SHOTS = os.environ.get("LAM_SCREENSHOTS")


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args: object) -> None:
        pass


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > CHANGED


def _centroid(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([cols.mean(), rows.mean()])


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """A folder served on 127.0.0.1: the page, the renderer's module build, the edited and the unedited archive."""
    module = package_file(MODULE)
    nyx_zip, p21_zip = realdata_path("lam_nyx.zip"), realdata_path("lam_p2-1.zip")
    root = tmp_path_factory.mktemp("lam_site")
    nyx, rig = read_lam(nyx_zip)
    p21, _ = read_lam(p21_zip)
    labels = pd.read_parquet(GROUND_TRUTH)
    goatee = gt.with_attrs(p21.iloc[labels.loc[labels["part"] == "beard", "gaussian"]].reset_index(drop=True), p21)
    result = merge_segment(nyx, goatee, "replacement", n=2)
    (root / "nyx_goatee.zip").write_bytes(write_lam(result.merged, rig, nyx_zip.read_bytes(), str(nyx_zip), name="nyx_goatee"))
    (root / "lam_nyx.zip").symlink_to(nyx_zip)
    (root / "index.html").symlink_to(PAGE)
    (root / module.name).symlink_to(module)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_Quiet, directory=str(root)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    points = globalize(result.merged, rig, rig.neutral_timestep)[gt.POSITION].to_numpy()[result.transferred]
    yield f"http://127.0.0.1:{server.server_address[1]}", points
    server.shutdown()


def _pictures(url: str, archive: str, points: np.ndarray) -> dict[str, np.ndarray]:
    """One page load of ``archive``: the picture at rest, with jawOpen = 1, and where ``points`` project."""
    try:
        context = chromium_page(SIZE, SIZE)
        page = context.__enter__()
    except BrowserUnavailable as exc:
        pytest.fail(f"the LAM renderer test needs headless Chromium: {exc}")
    try:
        page.goto(f"{url}/index.html?zip=./{archive}")
        page.wait_for_function("window.loaded || window.failed", timeout=LOAD_TIMEOUT_MS, polling=500)
        assert page.evaluate("window.failed") is None, f"{archive}: {page.evaluate('window.failed')}"

        def after_frames(n: int = 3) -> np.ndarray:  # morphs apply in the shader; the async depth sort needs a few frames
            start = page.evaluate("window.frames")
            page.wait_for_function(f"window.frames > {start + n}", timeout=LOAD_TIMEOUT_MS, polling=250)
            return screenshot(page)

        out = {"rest": after_frames()}
        page.evaluate("window.weights = {jawOpen: 1}")
        out["jaw"] = after_frames()
        out["projected"] = np.asarray(
            page.evaluate(
                """(pts) => { const c = window.renderer.viewer.camera; c.updateMatrixWorld();
                   return pts.map(p => { const v = c.position.clone().set(p[0], p[1], p[2]).project(c);
                                         return [(v.x + 1) / 2 * innerWidth, (1 - v.y) / 2 * innerHeight]; }); }""",
                points.tolist(),
            )
        )
        return out
    finally:
        context.__exit__(None, None, None)


def _keep(pictures: dict[str, dict[str, np.ndarray]], box: tuple[slice, slice]) -> None:
    """The docs' picture: unedited at rest, edited at rest, edited with jawOpen = 1, around the face, 2x."""
    if not SHOTS:
        return
    folder = Path(SHOTS)
    folder.mkdir(parents=True, exist_ok=True)
    panels = [pictures["target"]["rest"][box], pictures["edited"]["rest"][box], pictures["edited"]["jaw"][box]]
    strip = np.concatenate([np.pad(p, ((0, 0), (0, 6), (0, 0)), constant_values=255) for p in panels], axis=1)[:, :-6]
    image = Image.fromarray(strip.astype(np.uint8))
    image.resize((image.width * 2, image.height * 2), Image.LANCZOS).save(folder / "lam_renderer_nyx_goatee.png")


def test_lam_renderer_draws_the_goatee_on_nyx_and_moves_it_with_the_jaw(site):
    url, points = site
    pictures = {"target": _pictures(url, "lam_nyx.zip", points), "edited": _pictures(url, "nyx_goatee.zip", points)}
    target, edited = pictures["target"], pictures["edited"]
    for who, shots in pictures.items():
        head = (shots["rest"] < 235).any(axis=2).mean()
        assert head > 0.2, f"{who}: only {head:.0%} of the picture is not background"
    assert _changed(target["rest"], target["jaw"]).sum() > 200  # the renderer honours jawOpen at all
    landed = edited["projected"]
    low, high = np.floor(landed.min(0)).astype(int) - 8, np.ceil(landed.max(0)).astype(int) + 8
    near = np.zeros((SIZE, SIZE), dtype=bool)
    near[max(low[1], 0) : high[1], max(low[0], 0) : high[0]] = True
    at_rest = _changed(edited["rest"], target["rest"])
    assert at_rest.sum() > 30, f"the goatee changes only {at_rest.sum()} pixels"
    inside = at_rest[near].sum() / at_rest.sum()
    assert inside > 0.8, f"only {inside:.0%} of the changed pixels lie where the goatee's Gaussians project"
    with_jaw = _changed(edited["jaw"], target["jaw"])
    assert with_jaw.sum() > 30
    drop = _centroid(with_jaw)[1] - _centroid(at_rest)[1]
    assert drop > 3, f"the goatee moved {drop:.1f} px down with jawOpen = 1"
    centre = ((low + high) // 2).clip(0, SIZE)
    half = 90
    box = (slice(max(centre[1] - 2 * half, 0), centre[1] + half), slice(max(centre[0] - half, 0), centre[0] + half))
    _keep(pictures, box)
