"""The pipelines on a real ``distributed.LocalCluster`` of 2 worker processes, against the sequential runner.

One throwaway project of three tiny demo avatars (synthesized and segmented once, sequentially) serves
every test here: Dask runs must give the sequential runner's segment tables and Table 1, log to one
MLflow run, stop with the node, the avatar and the cause, and survive a worker killed mid-task.
"""

from __future__ import annotations

import faulthandler
import json
import os
import shutil
import signal
import threading
import time
from pathlib import Path

import mlflow
import pandas as pd
import pytest
import yaml
from distributed import Client, LocalCluster
from kedro.framework.hooks.manager import _create_hook_manager
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project
from kedro.io import DataCatalog, MemoryDataset
from kedro.io.core import Version
from kedro.pipeline import node, pipeline
from kedro_datasets.pandas import ParquetDataset

from faceparts_pipeline.runners import DaskRunner, NodeFailedError
from faceparts_pipeline.runners.dask_runner import WorkerError, cluster_shape, node_name_of
from tests.pipelines.conftest import PROJECT_ROOT, TINY, TINY_SEGMENT, TINY_SWEEP, _merge, latest_run, tracking_client

AVATARS = ["tiny_00", "tiny_01", "tiny_02"]
EVALUATE = {"profile": "quick", "image_size": 128, "timesteps": 2, "views": {"front": [0.0, 0.0]}}
SWAP = {
    "transfers": [
        {"source": "tiny_00", "segments": ["beard"], "target": "tiny_01"},
        {"source": "tiny_00", "segments": ["beard"], "target": "tiny_02"},
    ]
}


CASE_TIMEOUT_S = 600  # a case that runs longer is a hang: dump every thread's stack and end this process


@pytest.fixture(autouse=True)
def hang_guard():
    """No case can hang the suite: past ``CASE_TIMEOUT_S`` the process prints every thread's traceback and exits."""
    faulthandler.dump_traceback_later(CASE_TIMEOUT_S, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


def _latest(path: Path) -> pd.DataFrame:
    return ParquetDataset(filepath=str(path), version=Version(None, None)).load()


class Project:
    """A copy of this project with three tiny avatars; ``run`` is ``kedro run`` through a real session."""

    def __init__(self, root: Path):
        self.root, self.cache = root, {}

    def run(self, name: str, runner: DaskRunner | None = None, **params) -> None:
        for _ in range(1000):  # a failed run leaves its MLflow run on the stack
            if mlflow.active_run() is None:
                break
            try:
                mlflow.end_run()
            except mlflow.exceptions.MlflowException:
                pass
        bootstrap_project(self.root)
        with KedroSession.create(project_path=self.root, runtime_params=params or None) as session:
            session.run(pipeline_names=[name], runner=runner)

    def segments(self) -> dict[str, pd.DataFrame]:
        out = self.root / "data" / "07_model_output"
        return {a: _latest(out / a / "segments.parquet") for a in AVATARS} | {
            f"{a}.clusters": _latest(out / a / "clusters.parquet") for a in AVATARS
        }

    def table1(self) -> pd.DataFrame:
        return _latest(self.root / "data" / "08_reporting" / "evaluation" / "table1.parquet")

    def sequential_table1(self) -> pd.DataFrame:
        if "table1" not in self.cache:
            self.run("swap", swap=SWAP)
            self.run("evaluate", evaluate=EVALUATE)
            self.cache["table1"] = self.table1()
        return self.cache["table1"]


@pytest.fixture(scope="module")
def tiny_project(tmp_path_factory) -> Project:
    root = tmp_path_factory.mktemp("dask") / "project"
    root.mkdir()
    shutil.copy(PROJECT_ROOT / "pyproject.toml", root)
    (root / "src").mkdir()
    shutil.copytree(PROJECT_ROOT / "conf" / "base", root / "conf" / "base")
    (root / "conf" / "local").mkdir()
    shutil.copy(PROJECT_ROOT / "conf" / "logging.yml", root / "conf")
    segment = yaml.safe_load((PROJECT_ROOT / "conf" / "base" / "parameters_segment.yml").read_text())["segment"]
    tiny = {**TINY, "synthesize": {**TINY["synthesize"], "count": len(AVATARS)}, "segment": _merge(segment, TINY_SEGMENT)}
    tiny["sweep"] = TINY_SWEEP
    for name, values in tiny.items():
        (root / "conf" / "local" / f"parameters_{name}.yml").write_text(yaml.safe_dump({name: values}))
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(root)
        patch.setenv("KEDRO_DISABLE_TELEMETRY", "true")
        project = Project(root)
        project.run("synthesize")
        project.run("segment")
        project.cache["segments"] = project.segments()
        client = tracking_client()
        project.cache["segment_run"] = latest_run(client, "segment")
        yield project


def test_cluster_shape_never_oversubscribes_the_cores():
    assert cluster_shape(2) == (2, 1)
    assert cluster_shape(2, threads_per_worker=2) == (1, 2)
    assert cluster_shape(16, n_workers=4) == (4, 1)
    with pytest.raises(ValueError, match="exceeds the 2 cores"):
        cluster_shape(2, n_workers=2, threads_per_worker=2)


def test_segment_on_two_workers_gives_the_sequential_tables_and_one_mlflow_run(tiny_project):
    runner = DaskRunner(n_workers=2, threads_per_worker=1)
    tiny_project.run("segment", runner=runner)
    for name, table in tiny_project.segments().items():
        pd.testing.assert_frame_equal(table, tiny_project.cache["segments"][name], obj=name)  # same seeds, same labels
    for avatar in AVATARS:  # saved by the workers as a new version beside the sequential run's
        assert len(list((tiny_project.root / "data" / "07_model_output" / avatar / "segments.parquet").iterdir())) == 2
    workers = {t["worker"] for t in runner.task_stream}
    assert len(workers) == 2  # both worker processes took nodes
    sequential, dask = tiny_project.cache["segment_run"], latest_run(tracking_client(), "segment")
    assert dask.info.run_id != sequential.info.run_id and dask.info.status == "FINISHED"
    assert dask.data.params == sequential.data.params  # node parameters logged on the workers, into this run
    assert dask.data.metrics == pytest.approx(sequential.data.metrics, rel=1e-5)  # the loss differs in the 8th digit:
    # the workers train with 1 torch thread each, this process with 2 (another summation order); labels are equal
    artifacts = {a.path for a in tracking_client().list_artifacts(dask.info.run_id)}
    assert set(AVATARS) <= artifacts  # each avatar's pictures, logged by the workers


def test_one_worker_with_two_threads_gives_the_sequential_tables(tiny_project):
    runner = DaskRunner(n_workers=1, threads_per_worker=2)  # two nodes at once in one worker process
    tiny_project.run("segment", runner=runner)
    for name, table in tiny_project.segments().items():
        pd.testing.assert_frame_equal(table, tiny_project.cache["segments"][name], obj=name)
    assert len({t["worker"] for t in runner.task_stream}) == 1


def test_sweep_on_the_cluster_logs_a_child_run_per_cell_under_the_run(tiny_project):
    tiny_project.run("sweep", runner=DaskRunner(n_workers=2))
    client = tracking_client()
    parent = latest_run(client, "sweep")
    children = client.search_runs(
        [parent.info.experiment_id], filter_string=f"tags.mlflow.parentRunId = '{parent.info.run_id}'"
    )  # the hook that opens them ran on a worker, inside the run kedro-mlflow opened here
    assert len(children) == 4 and {(c.data.params["k"], c.data.params["eps"]) for c in children} == {
        (k, eps) for k in ("2", "3") for eps in ("auto", "0.006")
    }


def _checks(data: Path) -> dict[str, dict]:
    """Every swap check under ``data``, by transfer, without its version (a timestamp)."""
    out = {}
    for path in (data / "08_reporting" / "swaps").glob("*/*/ground_truth_check.json"):
        check = json.loads(path.read_text())
        check.pop("version")
        out[path.parent.parent.name] = check
    return out


def test_swap_and_evaluate_run_per_target_tasks_and_give_the_sequential_table1(tiny_project, tmp_path):
    sequential = tiny_project.sequential_table1()
    shared = tmp_path / "shared"  # another data root, as a folder every worker mounts would be
    shutil.copytree(tiny_project.root / "data", shared, ignore=shutil.ignore_patterns("swaps"))  # no swap results yet
    runner = DaskRunner(n_workers=2, threads_per_worker=1)
    tiny_project.run("swap", runner=runner, swap=SWAP, data_root=str(shared))
    swap_keys = {node_name_of(t["key"]) for t in runner.task_stream}
    assert {f"swap.{a}.transfer_onto" for a in AVATARS} <= swap_keys  # one task per target
    dask_checks, sequential_checks = _checks(shared), _checks(tiny_project.root / "data")
    assert set(dask_checks) == {"tiny_00__beard__tiny_01", "tiny_00__beard__tiny_02"}
    assert dask_checks == {name: sequential_checks[name] for name in dask_checks}  # written by the workers, under the root
    runner = DaskRunner(n_workers=2, threads_per_worker=1)
    tiny_project.run("evaluate", runner=runner, evaluate=EVALUATE)
    keys = {node_name_of(t["key"]) for t in runner.task_stream}
    assert {f"evaluate.{a}.{n}" for a in AVATARS for n in ("render_evaluation", "read_faces")} <= keys  # one unit per target
    assert "gather_readings" in keys and "report_table1" in keys
    pd.testing.assert_frame_equal(tiny_project.table1(), sequential)


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_failing_node_stops_the_run_naming_node_avatar_and_cause(tiny_project):
    tiny_project.sequential_table1()  # earlier results to keep
    out = tiny_project.root / "data" / "07_model_output"
    before = _snapshot(out)
    beardless = {"source": "tiny_01", "segments": ["beard"], "target": "tiny_00"}  # tiny_01 has no beard
    with pytest.raises(NodeFailedError) as info:
        tiny_project.run("swap", runner=DaskRunner(n_workers=2), swap=beardless)
    assert info.value.node == "swap.tiny_01.prepare_source" and info.value.avatar == "tiny_01"
    assert "avatar 'tiny_01'" in str(info.value) and "no segment named or numbered 'beard'" in str(info.value)
    assert "no segment named" in str(info.value.__cause__)  # the original error, with its traceback
    assert _snapshot(out) == before  # nothing of the finished avatars touched


def _overflow(depth: int) -> None:
    """A node whose error Dask cannot send as itself: a RecursionError's traceback is too deep to pickle."""

    def recurse(n: int) -> int:
        return recurse(n + 1) + 1

    recurse(depth)


class HoldsALock(Exception):
    """An error that does not pickle at all (a lock among its attributes)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.lock = threading.Lock()


def _lock_error(depth: int) -> None:
    raise HoldsALock(f"cannot go on at depth {depth}")


@pytest.mark.parametrize(
    ("func", "error_type", "says"),
    [(_overflow, "RecursionError", "maximum recursion depth exceeded"), (_lock_error, "HoldsALock", "cannot go on")],
)
def test_an_error_that_cannot_be_pickled_fails_the_run_naming_node_avatar_and_cause(tiny_project, func, error_type, says):
    failing = pipeline([node(func, "params:depth", None, name="fragile")], namespace="tiny_00", parameters={"params:depth"})
    catalog = DataCatalog({"params:depth": MemoryDataset(0)})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True) as cluster:  # an external scheduler
        runner = DaskRunner(address=cluster.scheduler_address)
        with pytest.raises(NodeFailedError) as info:  # before the fix Dask's client never heard of the failure
            runner.run(failing, catalog, hook_manager=_create_hook_manager())
    assert info.value.node == "tiny_00.fragile" and info.value.avatar == "tiny_00"
    assert f"node 'tiny_00.fragile' failed for avatar 'tiny_00': {error_type}: " in str(info.value)
    assert says in str(info.value)
    cause = info.value.__cause__
    assert isinstance(cause, WorkerError) and cause.error_type.endswith(error_type)
    assert "Traceback (most recent call last)" in cause.worker_traceback and func.__name__ in cause.worker_traceback


def test_a_worker_killed_mid_task_is_replaced_and_the_run_completes(tiny_project):
    sequential = tiny_project.sequential_table1()
    killed: dict[str, object] = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:

        def kill_one_reader() -> None:  # SIGKILL the worker process running a target's read_faces
            deadline = time.monotonic() + 300
            while time.monotonic() < deadline and not killed:
                for worker, keys in client.processing().items():
                    if any(".read_faces@" in k for k in keys):
                        killed["pid"] = client.run(os.getpid, workers=[worker])[worker]
                        killed["keys"] = list(keys)
                        os.kill(killed["pid"], signal.SIGKILL)
                        return
                time.sleep(0.05)

        watcher = threading.Thread(target=kill_one_reader, daemon=True)
        watcher.start()
        tiny_project.run("evaluate", runner=DaskRunner(address=cluster.scheduler_address), evaluate=EVALUATE)
        watcher.join(timeout=5)
        assert killed, "no read_faces task was seen running"
        assert killed["pid"] not in client.run(os.getpid).values()  # that process is gone, a new one took its place
    pd.testing.assert_frame_equal(tiny_project.table1(), sequential)  # nothing lost
