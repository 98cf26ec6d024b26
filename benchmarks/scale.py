"""The segment pipeline on N avatars: the sequential runner against every documented DaskRunner shape.

    python benchmarks/scale.py                       # 6 demo heads at the demo's size (50k Gaussians)
    python benchmarks/scale.py --avatars 2 --gaussians 20000 --epochs 10

Builds a throwaway copy of this project in a temporary folder, synthesizes the demo heads once, then
times ``kedro run --pipelines=segment`` in this process (the Dask workers are its children) with
the sequential runner, ``DaskRunner`` 2 workers x 1 thread, 1 worker x 2 threads, and 2 x 1 on an
already running cluster passed by its address (a ``LocalCluster`` started here stands in for a
remote one; its start is not timed). Each Dask run's labels (channels and clusters) are compared with
the sequential run's, Gaussian by Gaussian.

For each Dask run it says where the time went, against the sequential run: the start (session,
cluster processes importing torch, the project bootstrap, until the first task starts), the busy
seconds per step (a step's 1-thread time on a worker against its 2-thread time in one process),
transfers between workers, and the idle slot-seconds (a worker thread with nothing to run: the tail
when one worker finishes first). The last line is ``dask_over_sequential: <ratio>``, the runner's
default local shape (2 x 1 on 2 cores) over the sequential run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from collections import Counter
from pathlib import Path

import mlflow
import pandas as pd
import yaml
from distributed import LocalCluster
from kedro.framework.hooks import hook_impl
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project
from kedro.io.core import Version
from kedro_datasets.pandas import ParquetDataset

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


class StepTimes:
    """Seconds per step (node name without its avatar) of a sequential run: from one node's start to the next's."""

    def __init__(self) -> None:
        self.marks: list[tuple[float, str | None]] = []
        self.first_node_at: float | None = None  # epoch seconds

    @hook_impl
    def before_node_run(self, node) -> None:
        self.first_node_at = self.first_node_at or time.time()
        self.marks.append((time.perf_counter(), node.name))

    @hook_impl
    def after_pipeline_run(self) -> None:
        self.marks.append((time.perf_counter(), None))

    def per_step(self) -> Counter:
        out: Counter = Counter()
        for (start, name), (end, _) in zip(self.marks, self.marks[1:], strict=False):
            out[_step(name)] += end - start
        return out


def _step(name: str) -> str:
    return name.split("@", maxsplit=1)[0].rsplit(".", 1)[-1].split("-", 1)[0]


def run(root: Path, pipeline: str, runner: DaskRunner | None = None, hooks: tuple = ()) -> tuple[float, float]:
    """Wall seconds of one ``kedro run --pipelines=<pipeline>`` (session, MLflow run and all), and when it started."""
    while mlflow.active_run() is not None:
        mlflow.end_run()
    bootstrap_project(root)
    start = time.perf_counter()
    with KedroSession.create(project_path=root) as session:
        for hook in hooks:
            session._hook_manager.register(hook)  # noqa: SLF001 - a timing hook for this benchmark only
        session.run(pipeline_names=[pipeline], runner=runner)
    return time.perf_counter() - start, time.time() - (time.perf_counter() - start)


def labels(root: Path, avatars: list[str]) -> dict[str, pd.DataFrame]:
    """Each avatar's latest channels (the bottleneck's labels) and clusters tables (the last run's)."""
    out = root / "data" / "07_model_output"
    return {
        f"{a}.{name}": ParquetDataset(filepath=str(out / a / f"{name}.parquet"), version=Version(None, None)).load()
        for a in avatars
        for name in ("channels", "clusters")
    }


def differences(tables: dict[str, pd.DataFrame], expected: dict[str, pd.DataFrame]) -> str:
    """How the tables differ from the sequential run's: rows with another value, per kind of table."""
    changed, rows = Counter(), Counter()
    for name, table in tables.items():
        kind, reference = name.rsplit(".", 1)[-1], expected[name]
        rows[kind] += len(reference)
        if table.shape != reference.shape or list(table.columns) != list(reference.columns):
            changed[kind] += len(reference)
        else:
            got, want = table.reset_index(drop=True), reference.reset_index(drop=True)
            differ = (got != want) & ~(got.isna() & want.isna())  # NaN (a channel's unused eps) equals NaN here
            changed[kind] += int(differ.any(axis=1).sum())
    if not sum(changed.values()):
        return "labels equal to the sequential run's"
    return "labels NOT equal to the sequential run's: " + ", ".join(
        f"{kind} {changed[kind]} of {rows[kind]} Gaussians differ" for kind in rows
    )


def breakdown(runner: DaskRunner, wall: float, started: float, slots: int, sequential: Counter) -> list[str]:
    """Where a Dask run's wall time went, from the task stream Dask recorded."""
    busy: Counter = Counter()
    moved = 0.0
    first = last = None
    for task in runner.task_stream:
        for part in task["startstops"]:
            first = part["start"] if first is None else min(first, part["start"])
            last = part["stop"] if last is None else max(last, part["stop"])
            if part["action"] == "compute":
                busy[_step(task["key"])] += part["stop"] - part["start"]
            else:
                moved += part["stop"] - part["start"]
    span = (last or 0.0) - (first or 0.0)
    lines = [
        f"    start (session, cluster, bootstrap) until the first task: {(first or started) - started:.1f} s; "
        f"tasks {span:.1f} s; after the last task: {wall - ((first or started) - started) - span:.1f} s",
        f"    busy {sum(busy.values()):.1f} slot-s (sequential steps {sum(sequential.values()):.1f} s), "
        f"transfers {moved:.1f} s, idle {slots * span - sum(busy.values()):.1f} slot-s of {slots} x {span:.1f}",
    ]
    for step, seconds in sorted(busy.items(), key=lambda kv: -kv[1]):
        lines.append(f"      {step:<20} {seconds:7.1f} slot-s (sequential {sequential.get(step, 0.0):6.1f} s)")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--avatars", type=int, default=6, help="demo heads (default 6, as make demo)")
    parser.add_argument("--gaussians", type=int, default=None, help="Gaussians per head (default: the demo's 50k)")
    parser.add_argument("--epochs", type=int, default=None, help="training epochs (default: the conf's)")
    args = parser.parse_args()
    os.environ.setdefault("KEDRO_DISABLE_TELEMETRY", "true")
    report: list[str] = []

    def say(line: str) -> None:  # printed at once, and again together at the end (Kedro's logs go between)
        report.append(line)
        print(line, flush=True)

    load = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="faceparts_scale_") as tmp:
        root = make_project(Path(tmp), args.avatars, args.gaussians, args.epochs)
        avatars = [f"demo_{i:02d}" for i in range(args.avatars)]
        os.chdir(root)
        say(f"{args.avatars} demo heads, {args.gaussians or 'demo default'} Gaussians each; {available_cores()} cores")
        say(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        say(f"synthesize: {run(root, 'synthesize')[0]:.1f} s")
        steps = StepTimes()
        sequential, started = run(root, "segment", hooks=(steps,))
        expected = labels(root, avatars)
        say(f"segment, SequentialRunner: {sequential:.1f} s ({sequential / args.avatars:.1f} s per avatar)")
        say(f"    start (session) until the first node: {(steps.first_node_at or started) - started:.1f} s")
        times = {}
        shapes = [("2 workers x 1 thread", 2, 1, False), ("1 worker x 2 threads", 1, 2, False)]
        shapes.append(("2 x 1, external scheduler address", 2, 1, True))
        for shape, workers, threads, external in shapes:
            if external:
                with LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True) as cluster:
                    runner = DaskRunner(address=cluster.scheduler_address, task_threads=1)
                    wall, started = run(root, "segment", runner)
            else:
                runner = DaskRunner(n_workers=workers, threads_per_worker=threads)
                wall, started = run(root, "segment", runner)
            times[shape] = wall
            same = differences(labels(root, avatars), expected)
            say(f"segment, DaskRunner {shape}: {wall:.1f} s ({wall / args.avatars:.1f} s per avatar); {same}")
            for line in breakdown(runner, wall, started, workers * threads, steps.per_step()):
                say(line)
        for shape, seconds in times.items():
            say(f"dask_over_sequential ({shape}): {seconds / sequential:.2f}")
        load = os.getloadavg()
        say(f"load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
        say(f"dask_over_sequential: {times['2 workers x 1 thread'] / sequential:.2f}")
    print("\n".join(["", "=== benchmarks/scale.py ===", *report]))


if __name__ == "__main__":
    main()
