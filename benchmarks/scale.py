"""The segment pipeline on N avatars: sequential runner vs DaskRunner (2 workers x 1 thread, 1 worker x 2 threads).

    python benchmarks/scale.py                       # 6 demo heads at the demo's size (50k Gaussians)
    python benchmarks/scale.py --avatars 3 --gaussians 20000 --epochs 10

Builds a throwaway copy of this project in a temporary folder, synthesizes the demo heads once,
then times ``kedro run --pipelines=segment`` with each runner in this process (the Dask workers are
its children), and prints the wall times, the per-avatar cost and, last, the ratio of the Dask
run (the runner's default shape on 2 cores: 2 workers x 1 thread) over the sequential one.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import mlflow
import yaml
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project

from faceparts_pipeline.runners import DaskRunner
from faceparts_pipeline.runners.dask_runner import available_cores

ROOT = Path(__file__).resolve().parents[1]


def make_project(folder: Path, avatars: int, gaussians: int | None, epochs: int | None) -> Path:
    """A copy of the project's conf with ``avatars`` demo heads (and smaller ones / shorter training if asked)."""
    root = folder / "project"
    (root / "src").mkdir(parents=True)
    shutil.copy(ROOT / "pyproject.toml", root)
    shutil.copytree(ROOT / "conf" / "base", root / "conf" / "base")
    shutil.copy(ROOT / "conf" / "logging.yml", root / "conf")
    local = root / "conf" / "local"
    local.mkdir()
    synth = yaml.safe_load((ROOT / "conf" / "base" / "parameters_synthesize.yml").read_text())["synthesize"]
    synth["count"] = avatars
    if gaussians:
        synth["gaussians_per_avatar"] = gaussians
    (local / "parameters_synthesize.yml").write_text(yaml.safe_dump({"synthesize": synth}))
    if epochs:
        segment = yaml.safe_load((ROOT / "conf" / "base" / "parameters_segment.yml").read_text())["segment"]
        segment["training"]["epochs"] = epochs
        (local / "parameters_segment.yml").write_text(yaml.safe_dump({"segment": segment}))
    return root


def run(root: Path, pipeline: str, runner: DaskRunner | None = None) -> float:
    """Wall seconds of one ``kedro run --pipelines=<pipeline>`` (session, MLflow run and all)."""
    while mlflow.active_run() is not None:
        mlflow.end_run()
    bootstrap_project(root)
    start = time.perf_counter()
    with KedroSession.create(project_path=root) as session:
        session.run(pipeline_names=[pipeline], runner=runner)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--avatars", type=int, default=6, help="demo heads (default 6, as make demo)")
    parser.add_argument("--gaussians", type=int, default=None, help="Gaussians per head (default: the demo's 50k)")
    parser.add_argument("--epochs", type=int, default=None, help="training epochs (default: the conf's)")
    args = parser.parse_args()
    os.environ.setdefault("KEDRO_DISABLE_TELEMETRY", "true")
    with tempfile.TemporaryDirectory(prefix="faceparts_scale_") as tmp:
        root = make_project(Path(tmp), args.avatars, args.gaussians, args.epochs)
        os.chdir(root)
        print(f"{args.avatars} demo heads, {args.gaussians or 'demo default'} Gaussians each; {available_cores()} cores")
        print(f"synthesize: {run(root, 'synthesize'):.1f} s")
        sequential = run(root, "segment")
        print(f"segment, SequentialRunner: {sequential:.1f} s ({sequential / args.avatars:.1f} s per avatar)")
        times = {}
        for workers, threads in ((2, 1), (1, 2)):
            shape = f"{workers} workers x {threads} threads"
            times[shape] = run(root, "segment", DaskRunner(n_workers=workers, threads_per_worker=threads))
            print(f"segment, DaskRunner {shape}: {times[shape]:.1f} s ({times[shape] / args.avatars:.1f} s per avatar)")
        for shape, seconds in times.items():
            print(f"dask_over_sequential ({shape}): {seconds / sequential:.2f}")
        print(f"dask_over_sequential: {times['2 workers x 1 threads'] / sequential:.2f}")


if __name__ == "__main__":
    main()
