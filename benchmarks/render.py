"""Seconds per 512x512 frame of the CPU renderer, and how it scales with the number of Gaussians.

Demo avatars of 25k / 50k / 100k / 200k Gaussians, three-quarter view, medians of several runs in
one process (the first, compiling run is not counted). Last line: ``seconds_per_frame_100k: <x>``.
Run: ``.venv/bin/python benchmarks/render.py`` (or ``make benchmark``).
"""

from __future__ import annotations

import statistics
import time

import numba
import torch

from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.render import orbit_camera, render
from faceparts_pipeline.render.pictures import avatar_splats

SIZES = [25_000, 50_000, 100_000, 200_000]
RUNS = 5


def seconds_per_frame(n: int, camera) -> float:
    avatar = synthesize_avatar("bench", 0, num_gaussians=n, num_timesteps=1, seed=0)
    splats = avatar_splats(avatar.gaussians, avatar.rig, 0)
    render(splats, camera)  # warm-up (numba compiles on first use; cached afterwards)
    times = []
    for _ in range(RUNS):
        start = time.perf_counter()
        render(splats, camera)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    camera = orbit_camera(40.0, 5.0, size=512)
    print(f"threads: numba {numba.get_num_threads()}, torch {torch.get_num_threads()}; 512x512, median of {RUNS}")
    print(f"{'gaussians':>10} {'s/frame':>8} {'vs 25k':>7}")
    results = {}
    for n in SIZES:
        results[n] = seconds_per_frame(n, camera)
        print(f"{n:>10} {results[n]:>8.3f} {results[n] / results[SIZES[0]]:>6.2f}x", flush=True)
    print(f"seconds_per_frame_100k: {results[100_000]:.3f}")


if __name__ == "__main__":
    main()
