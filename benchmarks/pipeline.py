"""Per-stage timings of the segment pipeline on one 100k-Gaussian head, and of the paper-profile evaluate.

Segment: a demo head of 100k Gaussians (``synthesize_avatar`` at that size, identity 0: beard and
mustache) is written as ``point_cloud.ply`` + ``rig.npz`` and taken through the segment pipeline's own
node functions in their order, each input read back through the project's datasets as often as the
Kedro pipeline reads it (``point_cloud`` and ``rig`` by five nodes each), every output written through
the catalog's dataset types. The conf's parameters (``conf/base/parameters_*.yml``) are used unchanged.

Evaluate (paper profile: 3 views at 512 px): two 50k demo heads (the size ``make demo`` makes) and a
small plan, one transfer per class (beard, eyebrows, eyes, mustache of head 0 onto head 1, the
segments taken from head 0's true parts so no second network is trained), at ``EVAL_TIMESTEPS`` of
the paper's 20 timestamps. Measured per frame: rendering an original, rendering an edit (per class),
PNG write + read (Kedro saves every render and ``read_faces`` loads it), and each face model. The
full protocol (six demo heads: 90 transfers and 6 originals, 20 timestamps x 3 views = 5,760 frames)
is extrapolated from those per-frame costs.

Last two lines: ``segment_seconds_per_100k: <x>`` and ``paper_profile_minutes_estimate: <y>``.
Run: ``.venv/bin/python benchmarks/pipeline.py`` (or ``make benchmark``); ``--skip-evaluate`` for the
segment half only.
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numba
import numpy as np
import pandas as pd
import torch
import yaml
from kedro_datasets.pandas import ParquetDataset
from PIL import Image as PILImage
from plyfile import PlyData

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset, ImageDataset, RigDataset, TorchModelDataset
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.evaluate.protocol import TRANSFER, resolve_settings
from faceparts_pipeline.evaluate.readings import FaceModels
from faceparts_pipeline.evaluate.render_set import render_evaluation_set
from faceparts_pipeline.formats.gaussian_ply import read_ply, write_gaussian_ply
from faceparts_pipeline.pipelines.segment import nodes, region_nodes
from faceparts_pipeline.render import orbit_camera
from faceparts_pipeline.render.pictures import avatar_splats
from faceparts_pipeline.render.projection import project, project_cpu
from faceparts_pipeline.render.rasterize import TILE, bin_gaussians, composite
from faceparts_pipeline.segment.inputs import build_features, globalize_avatar
from faceparts_pipeline.segment.model import DisentanglerConfig, PointInputs
from faceparts_pipeline.segment.train import TrainingConfig, train_disentangler

ROOT = Path(__file__).resolve().parents[1]
SEGMENT_GAUSSIANS = 100_000
EVAL_GAUSSIANS = 50_000
EVAL_TIMESTEPS = 4  # of the paper's 20: per-frame costs do not depend on how many
POINT_CLOUD_READS = RIG_READS = 5  # nodes of the segment pipeline that take `point_cloud` / `rig` as input
# the full paper protocol on make demo's six heads (conf/base/parameters_evaluate.yml, paper profile)
PAPER_ORIGINALS, PAPER_TIMESTEPS = 6, 20
PAPER_TRANSFERS = {"beard": 3 * 5, "eyebrows": 6 * 5, "eyes": 6 * 5, "mustache": 3 * 5}  # sources x 5 targets
CLASS_PARTS = {"beard": ["beard"], "eyebrows": ["left_eyebrow", "right_eyebrow"], "eyes": ["left_eye", "right_eye"],
               "mustache": ["mustache"]}  # fmt: skip


def _params(name: str) -> dict:
    return yaml.safe_load((ROOT / "conf" / "base" / f"parameters_{name}.yml").read_text())[name]


class Stages:
    """Wall-clock seconds per named stage (summed when a stage runs several times)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)

    def time(self, name: str, func, *args, **kwargs):
        start = time.perf_counter()
        out = func(*args, **kwargs)
        self.seconds[name] += time.perf_counter() - start
        return out


def segment_benchmark(folder: Path) -> dict[str, float]:
    """Seconds per stage of the segment pipeline on one 100k head (see the module docstring)."""
    avatar = synthesize_avatar("bench_00", 0, num_gaussians=SEGMENT_GAUSSIANS, num_timesteps=24, seed=42)
    raw = folder / "01_raw" / "bench_00"
    ply, rig_ds = AvatarPLYDataset(filepath=str(raw / "point_cloud.ply")), RigDataset(filepath=str(raw / "rig.npz"))
    ply.save(avatar.gaussians)
    rig_ds.save(avatar.rig)
    segment, render, regions = _params("segment"), _params("render"), _params("regions")
    s = Stages()

    def out(name: str, value, kind=ParquetDataset) -> None:  # every output goes through its dataset, as in Kedro
        s.time("save outputs", kind(filepath=str(folder / name)).save, value)

    table = s.time("load point_cloud.ply", ply.load)
    rig = s.time("load rig.npz", rig_ds.load)
    for _ in range(POINT_CLOUD_READS - 1):
        s.time("load point_cloud.ply", ply.load)
    for _ in range(RIG_READS - 1):
        s.time("load rig.npz", rig_ds.load)
    region_table, per_gaussian, regions_png = s.time("regions (landmarks)", region_nodes.find_avatar_regions, table, rig, regions)
    s.time("regions (landmarks)", region_nodes.region_scores, region_table, rig)
    out("regions.parquet", region_table)
    out("gaussian_regions.parquet", per_gaussian)
    out("regions.png", regions_png, ImageDataset)
    world = s.time("globalize", globalize_avatar, table, rig, segment)
    out("global_gaussians.parquet", world)
    features = s.time("features", build_features, world)
    out("features.parquet", features)
    xyz = features[nodes.INPUT_COLUMNS].to_numpy(np.float32)
    s.time("lookup (x1, inside training)", PointInputs.build, xyz, DisentanglerConfig.from_dict(segment["model"]))
    checkpoint, history = s.time("training", nodes.train_model, features, segment)
    s.seconds["training"] -= s.seconds["lookup (x1, inside training)"]
    out("disentangler.pt", checkpoint, TorchModelDataset)
    out("training_history.parquet", history)
    channels = s.time("labels", nodes.label_gaussians, checkpoint, features)
    out("channels.parquet", channels)
    clusters = s.time("clustering", nodes.cluster_segments, world, channels, rig, table, per_gaussian, segment)
    out("clusters.parquet", clusters)
    segments, members, plys = s.time("catalog", nodes.catalog_segments, table, world, clusters, per_gaussian, segment)
    out("segments.parquet", segments)
    out("segment_gaussians.parquet", members)
    for key, part in plys.items():
        out(f"segments/{key}.ply", part, AvatarPLYDataset)
    sheet = s.time("pictures", nodes.draw_segments, table, rig, clusters, segments, render)
    out("segments.png", sheet, ImageDataset)
    truth = avatar.ground_truth
    scores = s.time("score + metrics", nodes.score_segmentation, clusters, truth)
    s.time("score + metrics", nodes.segment_metrics, history, clusters, segments, {}, scores)
    epochs = len(history)  # the stop rule's, at most segment.training.epochs
    mean_iou = np.mean(list(scores["best_iou"].values()))
    print(f"segment: {SEGMENT_GAUSSIANS} Gaussians, {epochs} epochs, {len(segments)} segments, "
          f"ARI segments {scores['ari_segments']:.3f}, mean best IoU {mean_iou:.3f}")  # fmt: skip
    stages = dict(s.seconds)
    stages["bf16_ratio"] = bf16_ratio(features, segment)
    return stages


def bf16_ratio(features: pd.DataFrame, segment: dict, rounds: int = 5) -> float:
    """Median per-round ratio of a float32 epoch's seconds to a bf16-autocast epoch's (alternating, one process)."""
    xyz = features[nodes.INPUT_COLUMNS].to_numpy(np.float32)
    targets = features[nodes.FEATURE_NAMES].to_numpy(np.float32)
    model = DisentanglerConfig.from_dict(segment["model"])
    base = {**segment["training"], "epochs": 1, "stop_patience": 0}
    seconds = {False: [], True: []}
    for _ in range(rounds):
        for bf16 in (False, True):
            result = train_disentangler(xyz, targets, model, TrainingConfig(**{**base, "cpu_bf16": bf16}), progress=False)
            seconds[bf16].append(result.epoch_seconds[0])
    print(f"one epoch, {len(xyz)} Gaussians: float32 {statistics.median(seconds[False]):.2f} s, "
          f"bf16 autocast {statistics.median(seconds[True]):.2f} s (medians of {rounds}, alternating)")  # fmt: skip
    return statistics.median(f / b for f, b in zip(seconds[False], seconds[True], strict=True))


@numba.njit(parallel=True, fastmath=True)
def _composite_exp_everywhere(offsets, ids, xy, conic, radius, rgb, opacity, width, height, tile, background):
    """The compositor as it was: an exp for every pixel of a Gaussian's box (the baseline of the cut-off)."""
    tiles_x = (width + tile - 1) // tile
    out = np.empty((height, width, 3), dtype=np.float32)
    for t in numba.prange(tiles_x * ((height + tile - 1) // tile)):
        x0, y0 = (t % tiles_x) * tile, (t // tiles_x) * tile
        x1, y1 = min(x0 + tile, width), min(y0 + tile, height)
        acc = np.zeros((tile, tile, 3), dtype=np.float32)
        trans = np.ones((tile, tile), dtype=np.float32)
        for k in range(offsets[t], offsets[t + 1]):
            g = ids[k]
            gx, gy, r = xy[g, 0], xy[g, 1], radius[g]
            for py in range(max(y0, int(gy - r)), min(y1, int(gy + r) + 1)):
                dy = py + 0.5 - gy
                for px in range(max(x0, int(gx - r)), min(x1, int(gx + r) + 1)):
                    tr = trans[py - y0, px - x0]
                    if tr < 1e-4:
                        continue
                    dx = px + 0.5 - gx
                    power = -0.5 * (conic[g, 0] * dx * dx + conic[g, 2] * dy * dy) - conic[g, 1] * dx * dy
                    if power > 0.0:
                        continue
                    alpha = min(0.99, opacity[g] * np.exp(power))
                    if alpha < 1.0 / 255.0:
                        continue
                    for ch in range(3):
                        acc[py - y0, px - x0, ch] += alpha * tr * rgb[g, ch]
                    trans[py - y0, px - x0] = tr * (1.0 - alpha)
        for py in range(y0, y1):
            for px in range(x0, x1):
                for ch in range(3):
                    out[py, px, ch] = acc[py - y0, px - x0, ch] + trans[py - y0, px - x0] * background[ch]
    return out


def _no_grad(func, *args):
    def call():
        with torch.no_grad():
            return func(*args)

    return call


def lever_ratios(rounds: int = 5) -> None:
    """In one process, alternating: the old and new PLY decoding, the torch and numba projections, and the
    compositor with and without its exp cut-off (training's denormals are flushed in every thread since
    they also changed labels between thread counts: segment.train.flush_denormals)."""
    avatar = synthesize_avatar("bench_00", 0, num_gaussians=SEGMENT_GAUSSIANS, num_timesteps=2, seed=42)
    data = write_gaussian_ply(avatar.gaussians)
    splats = avatar_splats(avatar.gaussians, avatar.rig, 0)
    camera = orbit_camera(30.0, 5.0, size=512)
    screen = project_cpu(splats, camera)  # compiled once, before timing
    order = np.argsort(screen.depth, kind="stable").astype(np.int64)
    offsets, ids = bin_gaussians(screen.xy, screen.radius, order, camera.width, camera.height, TILE)
    binned = (offsets, ids, screen.xy, screen.conic, screen.radius, screen.rgb, screen.opacity)
    frame = (camera.width, camera.height, TILE, np.zeros(3, dtype=np.float32))
    _composite_exp_everywhere(*binned, *frame), composite(*binned, *frame)  # compiled before timing
    pairs = {
        "PLY decode: plyfile per element / zero-copy view": (
            lambda: PlyData.read(io.BytesIO(data)), lambda: read_ply(data, "bench.ply")),
        "projection 512 px: torch / numba": (_no_grad(project, splats, camera), lambda: project_cpu(splats, camera)),
        "compositing 512 px: exp everywhere / cut-off": (
            lambda: _composite_exp_everywhere(*binned, *frame), lambda: composite(*binned, *frame)),
    }  # fmt: skip
    for name, (old, new) in pairs.items():
        ratios, olds, news = [], [], []
        for _ in range(rounds if "PLY" not in name else 1):  # seconds a round
            start = time.perf_counter()
            old()
            middle = time.perf_counter()
            new()
            end = time.perf_counter()
            olds.append(middle - start)
            news.append(end - middle)
            ratios.append((middle - start) / (end - middle))
        print(f"{name}: {statistics.median(olds):.3f} s / {statistics.median(news):.4f} s = {statistics.median(ratios):.1f}x")


def _truth_segments(avatar) -> pd.DataFrame:
    """Head 0's true parts as a segment_gaussians table (``segment_id`` = part name)."""
    members = avatar.gaussians.copy()
    members.insert(0, "segment_id", avatar.ground_truth["part"].astype(str).to_numpy())
    members.attrs = dict(avatar.gaussians.attrs)
    return members


def _render_save_args() -> dict:
    """The PNG settings of the catalog's evaluation renders."""
    catalog = yaml.safe_load((ROOT / "conf" / "base" / "catalog.yml").read_text())
    return catalog["{avatar}.evaluation_renders"]["dataset"].get("save_args", {})


def evaluate_benchmark(folder: Path) -> tuple[dict[str, float], float]:
    """Seconds per frame of each evaluate stage, and the paper protocol's extrapolated minutes."""
    heads = [synthesize_avatar(f"bench_{i:02d}", i, num_gaussians=EVAL_GAUSSIANS, num_timesteps=24, seed=42) for i in (0, 1)]
    settings = resolve_settings({"profile": "paper", "timesteps": EVAL_TIMESTEPS})
    source, target = heads
    data = {
        h.gaussians.attrs[gt.ATTR_AVATAR]: {"point_cloud": h.gaussians, "rig": h.rig, "segment_gaussians": _truth_segments(h)}
        for h in heads
    }
    plan = [
        {"name": f"bench_00__{cls}__bench_01", "kind": TRANSFER, "class": cls, "source": "bench_00",
         "segments": parts, "target": "bench_01"}
        for cls, parts in CLASS_PARTS.items()
    ]  # fmt: skip
    frames = render_evaluation_set(plan, data.__getitem__, settings)
    per: dict[str, list[float]] = defaultdict(list)
    images = {}
    png = ImageDataset(filepath=str(folder / "render.png"), save_args=_render_save_args())
    # Kedro saves the frames sorted (edits first, each rendering its original on first use); the originals
    # go first here so that each kind's cost is its own, the total the same
    for key in sorted(frames, key=lambda k: (not k.startswith("original/"), k)):
        start = time.perf_counter()
        image = frames[key]()
        kind = "render original" if key.startswith("original/") else f"render edit ({key.split('__')[1]})"
        per[kind].append(time.perf_counter() - start)
        start = time.perf_counter()
        png.save(PILImage.fromarray(image))  # as the catalog's evaluation_renders write it ...
        back = np.asarray(png.load().convert("RGB"))  # ... and read_faces reads it back
        per["PNG write + read"].append(time.perf_counter() - start)
        images[key] = back
    models = FaceModels.load(settings.identity_model)
    try:
        for rgb in images.values():
            start = time.perf_counter()
            models.identity.embed(rgb)
            per["identity (YuNet + SFace)"].append(time.perf_counter() - start)
            start = time.perf_counter()
            models.analysis.analyse(rgb)
            per["expression + pose (MediaPipe)"].append(time.perf_counter() - start)
        start = time.perf_counter()
        models.inception.features(list(images.values()))
        per["Inception (batched)"].append((time.perf_counter() - start) / len(images))
    finally:
        models.close()
    views = settings.protocol.views
    compiled = per["render original"][len(views) :]  # without the first frames (numba compiles)
    per["render original"] = compiled or per["render original"]
    seconds = {k: statistics.median(v) for k, v in per.items()}
    total_frames = (PAPER_ORIGINALS + sum(PAPER_TRANSFERS.values())) * PAPER_TIMESTEPS * len(views)
    per_frame_models = sum(seconds[k] for k in seconds if not k.startswith("render"))
    render_total = PAPER_ORIGINALS * PAPER_TIMESTEPS * len(views) * seconds["render original"]
    for cls, count in PAPER_TRANSFERS.items():
        render_total += count * PAPER_TIMESTEPS * len(views) * seconds[f"render edit ({cls})"]
    minutes = (render_total + total_frames * per_frame_models) / 60.0
    print(f"evaluate: paper profile, {len(views)} views at {settings.protocol.image_size} px, {EVAL_GAUSSIANS} Gaussians "
          f"per head; full protocol {total_frames} frames: rendering {render_total / 60:.1f} min, "
          f"face models + PNG {total_frames * per_frame_models / 60:.1f} min")  # fmt: skip
    return seconds, minutes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-evaluate", action="store_true")
    args = parser.parse_args()
    print(f"threads: torch {torch.get_num_threads()}; load average {os.getloadavg()[0]:.1f} at the start")
    lever_ratios()
    with tempfile.TemporaryDirectory() as tmp:
        stages = segment_benchmark(Path(tmp))
    ratio = stages.pop("bf16_ratio")
    total = sum(stages.values())
    print(f"{'segment stage (one 100k head)':<36} {'seconds':>8}")
    for name, value in stages.items():
        print(f"{name:<36} {value:>8.2f}")
    print(f"{'total':<36} {total:>8.2f}")
    print(f"training epoch float32 / bf16 autocast: {ratio:.2f}x")
    minutes = float("nan")
    if not args.skip_evaluate:
        with tempfile.TemporaryDirectory() as tmp:
            per_frame, minutes = evaluate_benchmark(Path(tmp))
        print(f"{'evaluate, per frame (paper profile)':<36} {'seconds':>8}")
        for name, value in per_frame.items():
            print(f"{name:<36} {value:>8.3f}")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    print(f"segment_seconds_per_100k: {total:.1f}")
    print(f"paper_profile_minutes_estimate: {minutes:.1f}")


if __name__ == "__main__":
    main()
