"""Viewer responsiveness: time to first frame and to switch timestep, for a 50k and a 100k demo head.

A throwaway project gets two demo heads from the project's own generator (same identity, 24
timesteps, 50k and 100k Gaussians); the viewer is started on it and headless Chromium (software
WebGL: SwiftShader, no GPU) opens the page. Per head:

- server: loading the avatar through the catalog and building its splat arrays (first timestep),
  and building one other timestep's arrays (what a slider move costs before anything is sent);
- browser, first frame: from ``page.goto`` until the head's pixels are drawn (and until they settle:
  the splat sorter runs in a web worker), the head picked in the avatar dropdown of an open page;
- browser, timestep switch: from setting the slider (server side, as a GUI event does) until the
  canvas shows the new pose; a revisited timestep (cached arrays) the same way.

Medians of ``--repeats`` switches. Screenshots themselves take tens of milliseconds, which bounds
the resolution of the browser numbers. Run: ``python benchmarks/viewer.py`` (``make benchmark``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import socket
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.viewer import start
from faceparts_pipeline.viewer.browser import chromium_page, open_viewer, screenshot, select_option, settled, wait_for
from faceparts_pipeline.viewer.server import LABEL

ROOT = Path(__file__).resolve().parents[1]
HEAD = (slice(150, 650), slice(230, 630))  # the head's part of a 1280x800 page (left of the GUI panel)
CHANGED = 40


def make_project(root: Path, sizes: list[int], timesteps: int) -> list[str]:
    """A project with this repository's conf and one demo head per size (no segments: one splat node each)."""
    root.mkdir(parents=True)
    shutil.copy(ROOT / "pyproject.toml", root)
    (root / "src").mkdir()
    shutil.copytree(ROOT / "conf" / "base", root / "conf" / "base")
    shutil.copy(ROOT / "conf" / "logging.yml", root / "conf")
    ids = [f"bench_{n // 1000}k" for n in sizes]
    (root / "conf" / "local").mkdir()
    (root / "conf" / "local" / "parameters.yml").write_text(yaml.safe_dump({"avatars": ids}))
    for avatar_id, n in zip(ids, sizes, strict=True):
        avatar = synthesize_avatar(avatar_id, 0, num_gaussians=n, num_timesteps=timesteps, seed=7)
        folder = root / "data" / "01_raw" / "avatars" / avatar_id
        AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).save(avatar.gaussians)
        RigDataset(filepath=str(folder / "rig.npz")).save(avatar.rig)
    return ids


def differs(a: np.ndarray, b: np.ndarray, fraction: float = 0.002) -> bool:
    return (np.abs(a[HEAD].astype(int) - b[HEAD].astype(int)).max(axis=2) > CHANGED).mean() > fraction


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def measure(project: Path, ids: list[str], repeats: int) -> list[dict]:
    results = []
    for avatar_id in ids:
        port = free_port()
        t0 = time.perf_counter()
        server, app = start(project, port=port, avatar=avatar_id)
        server_start = time.perf_counter() - t0
        shown = app.view.shown
        t0 = time.perf_counter()
        data = app.catalog.load_avatar(avatar_id)
        load_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        app.view.arrays(shown, 1)
        arrays_s = time.perf_counter() - t0
        with chromium_page() as page:
            t0 = time.perf_counter()
            page.goto(f"http://127.0.0.1:{port}")
            page.get_by_text(LABEL, exact=True).first.wait_for(timeout=120_000)  # sent over the websocket
            blank = np.full_like(screenshot(page), 255)
            wait_for(lambda: differs(screenshot(page), blank), timeout_s=300)
            first_s = time.perf_counter() - t0
            settled(page, HEAD, still_s=0.5)
            settled_s = time.perf_counter() - t0
            open_viewer(page, f"http://127.0.0.1:{port}")
            before = settled(page, HEAD, still_s=0.5)
            switches, revisits = [], []
            steps = shown.num_timesteps
            for i in range(repeats):
                for target, out in (((5 + 3 * i) % steps, switches), (0, revisits)):
                    t0 = time.perf_counter()
                    app.timestep.value = target  # as the slider's GUI event does
                    wait_for(lambda b=before: differs(screenshot(page), b), timeout_s=120, poll_s=0.02)
                    out.append(time.perf_counter() - t0)
                    before = settled(page, HEAD, still_s=0.5)
            if len(ids) > 1:  # picking another avatar in the dropdown of an open page
                other = next(a for a in ids if a != avatar_id)
                t0 = time.perf_counter()
                select_option(page, "Avatar", other)
                wait_for(lambda b=before: differs(screenshot(page), b, 0.0005), timeout_s=300, poll_s=0.02)
                pick_s = time.perf_counter() - t0
            else:
                pick_s = float("nan")
        server.stop()
        results.append(
            {
                "avatar": avatar_id,
                "gaussians": len(data.table),
                "server start (catalog + first arrays)": server_start,
                "load through the catalog": load_s,
                "splat arrays, one timestep": arrays_s,
                "browser: first head pixels": first_s,
                "browser: first frame settled": settled_s,
                "browser: switch timestep (median)": statistics.median(switches),
                "browser: back to a cached timestep (median)": statistics.median(revisits),
                "browser: pick it from another avatar": pick_s,
            }
        )
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50_000, 100_000])
    parser.add_argument("--timesteps", type=int, default=24)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        project = Path(tmp) / "project"
        t0 = time.perf_counter()
        ids = make_project(project, args.sizes, args.timesteps)
        print(f"demo heads {ids} generated in {time.perf_counter() - t0:.1f} s")
        os.chdir(project)  # the pipeline registry reads the avatar list from the working directory
        results = measure(project, ids, args.repeats)
    keys = [k for k in results[0] if k not in ("avatar", "gaussians")]
    print("\n| seconds | " + " | ".join(f"{r['gaussians'] // 1000}k" for r in results) + " |")
    print("|---|" + "---|" * len(results))
    for key in keys:
        print(f"| {key} | " + " | ".join(f"{r[key]:.2f}" for r in results) + " |")


if __name__ == "__main__":
    main()
