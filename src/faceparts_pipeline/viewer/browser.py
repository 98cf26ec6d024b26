"""Headless Chromium on a viewer page: for the browser test, the responsiveness benchmark and README screenshots.

Playwright (Microsoft's browser-automation library) drives the system's Chromium (Debian's
``chromium`` package; ``make test`` installs it where missing) over the DevTools protocol, given its
``executable_path``: ``playwright install`` and its browser download are never used. Chosen over
Selenium because it needs no driver binary matched to the browser's version (chromedriver), and its
locators wait for the React-rendered GUI by accessible label and role.

Without a GPU, WebGL runs on SwiftShader (ANGLE's CPU Vulkan), which Chromium only allows with
``--enable-unsafe-swiftshader``.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from io import BytesIO
from pathlib import Path

import numpy as np

from faceparts_pipeline.viewer.server import LABEL

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
SWIFTSHADER_FLAGS = ("--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist")


class BrowserUnavailable(RuntimeError):
    """No Chromium to start, or it did not start: the message says what to install."""


def find_chromium() -> str:
    """The Chromium executable: ``$CHROMIUM``, else the first of :data:`CHROMIUM_NAMES` on ``PATH``."""
    found = os.environ.get("CHROMIUM") or next((p for n in CHROMIUM_NAMES if (p := shutil.which(n))), None)
    if not found or not Path(found).exists():
        raise BrowserUnavailable(
            "no Chromium found (looked for $CHROMIUM and " + ", ".join(CHROMIUM_NAMES) + " on PATH): "
            "install Debian's package with `apt-get install -y chromium` (the Makefile's set-up does where it may)"
        )
    return found


@contextmanager
def chromium_page(width: int = 1280, height: int = 800) -> Iterator[object]:
    """A Playwright page in headless Chromium with software WebGL, closed afterwards."""
    try:
        from playwright.sync_api import Error, sync_playwright  # noqa: PLC0415  (test extra)
    except ImportError as exc:
        raise BrowserUnavailable("playwright is not installed: pip install -e '.[test]'") from exc
    executable = find_chromium()
    with sync_playwright() as pw:
        try:
            browser = pw.chromium.launch(executable_path=executable, headless=True, args=[*SWIFTSHADER_FLAGS, "--no-sandbox"])
        except Error as exc:
            raise BrowserUnavailable(f"{executable} did not start headless: {exc}") from exc
        try:
            page = browser.new_page(viewport={"width": width, "height": height})
            yield page
        finally:
            browser.close()


def screenshot(page) -> np.ndarray:
    """The page as an ``(H, W, 3)`` uint8 array."""
    from PIL import Image  # noqa: PLC0415

    return np.asarray(Image.open(BytesIO(page.screenshot())).convert("RGB"))


def open_viewer(page, url: str, timeout_s: float = 180.0, ready_text: str = LABEL) -> None:
    """Load the viewer and wait until it is connected, then close viser's "software WebGL" notice.

    Connected means the panel shows ``ready_text`` (the server's label, :data:`viewer.server.LABEL`): the
    server sends it over the websocket, whereas viser's own "Connected" text is shown only without a label.
    """
    page.goto(url)
    page.get_by_text(ready_text, exact=True).first.wait_for(timeout=timeout_s * 1000)
    for button in page.locator(".mantine-Notification-closeButton").all():
        button.click()


def wait_for(condition: Callable[[], bool], timeout_s: float = 60.0, poll_s: float = 0.1) -> float:
    """Seconds until ``condition()`` holds (polled); TimeoutError after ``timeout_s``."""
    start = time.perf_counter()
    while not condition():
        if time.perf_counter() - start > timeout_s:
            raise TimeoutError(f"condition not met in {timeout_s} s")
        time.sleep(poll_s)
    return time.perf_counter() - start


def settled(page, region: tuple[slice, slice], timeout_s: float = 60.0, still_s: float = 1.0) -> np.ndarray:
    """A screenshot once the pixels of ``region`` have not changed for ``still_s`` (splat sorting is asynchronous)."""
    last, since = screenshot(page), time.perf_counter()
    deadline = since + timeout_s
    while time.perf_counter() < deadline:
        time.sleep(0.25)
        now = screenshot(page)
        if not np.array_equal(now[region], last[region]):
            last, since = now, time.perf_counter()
        elif time.perf_counter() - since >= still_s:
            return now
    return last


def select_option(page, label: str, option: str) -> None:
    """Pick ``option`` in the viser (Mantine) dropdown labelled ``label``."""
    page.get_by_label(label, exact=True).first.click()
    page.get_by_role("option", name=option, exact=True).first.click()
