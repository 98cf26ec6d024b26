"""Run a Kedro pipeline on a Dask cluster: every node one Dask task, submitted with its dependencies.

Kedro's documented Dask deployment (a ``DaskRunner`` subclassing ``AbstractRunner``, a static
``_run_node_distributed`` that rebuilds the hooks on the worker, ``as_completed`` on the node
futures) brought to Kedro 1.7's runner API:

* Datasets the catalog knows are loaded and saved *on the workers*, through a small catalog of the
  node's own datasets sent with the task (so every worker must see the data root).
* Memory datasets (no catalog entry: ``swap_plan``, per-source parts) are *passed through Dask*: a
  task returns its memory outputs, the tasks that need them receive them as Dask dependencies,
  worker to worker, never through this process. Dask keeps a result until its consumers are done
  and recomputes it if the worker holding it dies.
* Hooks: the session's hook plugins (kedro-mlflow's among them, holding the run it opened) are
  copied to the worker and called there around the node, in a fresh thread so MLflow's per-thread
  run stack starts clean: node parameters, metrics and artifacts land in the run that
  ``before_pipeline_run`` opened, as with the sequential runner.
* Process-global state (Kedro's project settings and logging, MLflow's tracking URI, torch's thread
  count) is set once per worker process, by a worker plugin at start-up and under a lock, never by
  concurrent task threads (:func:`bootstrap_worker`).
* Faults: a node that raises stops the run (nothing new starts, running nodes finish) with
  :class:`NodeFailedError` naming the node, its avatar (namespace) and the cause; an error that
  cannot be pickled travels as a :class:`WorkerError` with its formatted traceback (Dask's client
  would otherwise never hear of it). A worker process that dies mid-task is Dask's business: the
  scheduler re-runs the task on another worker (``distributed.scheduler.allowed-failures``), and a
  re-run replaces the lost attempt's half-saved versioned outputs of this run's version. While
  nothing finishes the runner asks the scheduler, so no run waits forever on a lost report.

Without an address a ``distributed.LocalCluster`` of worker processes is started, sized so that
workers x threads <= cores, with torch / numba / OpenMP threads per task set so the product does not
oversubscribe either; ``DASK_SCHEDULER_ADDRESS`` (or ``address``) connects to an existing scheduler.
"""

from __future__ import annotations

import importlib
import logging
import os
import threading
import time
import traceback
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from itertools import chain
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cloudpickle
import kedro.framework.project as kedro_project
import mlflow
import numba
import tblib.pickling_support
import torch
from distributed import Client, LocalCluster, get_task_stream, wait
from distributed.core import collect_causes
from distributed.diagnostics.plugin import WorkerPlugin
from distributed.protocol import pickle as dask_pickle
from kedro.framework.hooks.manager import _create_hook_manager
from kedro.io import DataCatalog, MemoryDataset
from kedro.runner import AbstractRunner
from kedro.runner.task import Task

from faceparts_pipeline.segment.train import flush_denormals

if TYPE_CHECKING:
    from kedro.pipeline import Pipeline
    from kedro.pipeline.node import Node
    from pluggy import PluginManager

ADDRESS_ENV = "DASK_SCHEDULER_ADDRESS"
THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")
log = logging.getLogger(__name__)


class NodeFailedError(RuntimeError):
    """A node raised on a worker: which node, which avatar, and why (the original error is the cause)."""

    def __init__(self, node: str, avatar: str | None, cause: BaseException):
        self.node, self.avatar = node, avatar
        where = f"avatar '{avatar}'" if avatar else "no avatar (a pipeline-wide node)"
        kind = cause.error_type if isinstance(cause, WorkerError) else type(cause).__name__
        super().__init__(f"node '{node}' failed for {where}: {kind}: {cause}")


class WorkerError(Exception):
    """What a node raised on a worker when the error itself could not travel (it, or its traceback, does not pickle).

    Dask hangs on such an error (the client never marks the task failed), so the worker sends this
    instead: the original type's name, its message and the formatted traceback, all plain strings.
    """

    MAX_TRACEBACK = 6000  # characters kept (head and tail): Dask truncates longer errors

    def __init__(self, node: str, error_type: str, message: str, worker_traceback: str):
        super().__init__(node, error_type, message, worker_traceback)  # plain args: pickles as itself
        self.node, self.error_type, self.message, self.worker_traceback = node, error_type, message, worker_traceback

    @classmethod
    def of(cls, node: str, error: BaseException) -> WorkerError:
        """The portable stand-in for ``error`` (its chain of causes formatted, repeated frames folded by ``traceback``)."""
        text = "".join(traceback.format_exception(error))
        if len(text) > cls.MAX_TRACEBACK:
            half = cls.MAX_TRACEBACK // 2
            text = f"{text[:half]}\n[... {len(text) - 2 * half} characters left out ...]\n{text[-half:]}"
        return cls(node, type(error).__qualname__, str(error)[:1000], text)

    def __str__(self) -> str:
        return f"{self.message}\n\nTraceback on the worker (the error could not be sent as itself):\n{self.worker_traceback}"


def available_cores() -> int:
    """Cores this process may use (its CPU affinity where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def cluster_shape(cores: int, n_workers: int | None = None, threads_per_worker: int | None = None) -> tuple[int, int]:
    """``(workers, threads per worker)`` with workers x threads <= ``cores``; default one thread per worker process.

    Processes, not threads, by default: training and the numba renderer hold the GIL in places,
    and one process per task keeps torch's and numba's thread pools apart.
    """
    for name, value in (("n_workers", n_workers), ("threads_per_worker", threads_per_worker)):
        if value is not None and int(value) < 1:
            raise ValueError(f"DaskRunner parameter '{name}': expected a positive integer, found {value!r}")
    threads = int(threads_per_worker or 1)
    workers = int(n_workers) if n_workers is not None else max(1, cores // threads)
    if workers * threads > cores:
        raise ValueError(
            f"DaskRunner: {workers} workers x {threads} threads = {workers * threads} exceeds the {cores} cores here; "
            "lower n_workers / threads_per_worker, or start workers elsewhere and pass the scheduler's address"
        )
    return workers, threads


class ThreadLimits(WorkerPlugin):
    """Caps torch's and numba's thread pools in every worker process (and the OpenMP / BLAS env)."""

    name = "faceparts-thread-limits"

    def __init__(self, threads: int):
        self.threads = int(threads)

    def setup(self, worker: Any) -> None:
        apply_thread_limits(self.threads)


def apply_thread_limits(threads: int) -> None:
    """torch / numba / OpenMP threads of this process (numba cannot go above its launch-time pool), and denormals
    flushed in every thread the process starts from now on (before its pools exist: see ``flush_denormals``)."""
    flush_denormals()
    for key in THREAD_ENV:
        os.environ[key] = str(threads)
    torch.set_num_threads(threads)
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def _avatar_of(node: Node) -> str | None:
    """The avatar a node works for: the last part of its namespace (``demo_00.train_disentangler``,
    ``swap.demo_00.transfer_onto``)."""
    return node.namespace.rsplit(".", 1)[-1] if node.namespace else None


def task_key(node: Node, run: str) -> str:
    """``<step>-<node name>@<run>``: Dask groups tasks (and learns their durations) by the part before the first ``-``.

    One prefix per step (``train_disentangler``), shared by every avatar, lets the scheduler learn how
    long a step takes from its first task and place the others where they start soonest; a prefix
    per node left every task at Dask's 0.5 s guess, so long trainings queued behind each other on one
    worker while the other idled.
    """
    return f"{node.name.rsplit('.', 1)[-1]}-{node.name}@{run}"


def node_name_of(key: str) -> str:
    """The node name in a :func:`task_key`."""
    return key.split("@", 1)[0].split("-", 1)[1]


def _is_memory(catalog: Any, name: str) -> bool:
    return isinstance(catalog.get(name, fallback_to_runtime_pattern=True), MemoryDataset) and not name.startswith("params:")


_BOOTSTRAP_LOCK = threading.Lock()
_BOOTSTRAPPED: dict[str, str | None] = {}  # package name -> the MLflow tracking URI set for it


def bootstrap_worker(package_name: str | None, tracking_uri: str | None) -> None:
    """Configure the Kedro project (settings, pipelines, logging) and MLflow's tracking URI once per process.

    All of them are process-global, and Kedro's project settings are not safe to configure from two
    threads at once: a worker with several threads runs this under a lock, once (the plugin at worker
    start-up, or the first task of a process that has not got it yet). Kedro's ``configure_project``
    applies the project's logging configuration itself. The pipeline modules (torch, numba, the
    renderer, trimesh ...) are imported here too, so that no first task pays for them.
    """
    flush_denormals()  # before the process's thread pools start, so that all their threads inherit it
    with _BOOTSTRAP_LOCK:
        key = package_name or ""
        if key in _BOOTSTRAPPED and (tracking_uri is None or _BOOTSTRAPPED[key] == tracking_uri):
            return
        if package_name and key not in _BOOTSTRAPPED:
            kedro_project.configure_project(package_name)
            importlib.import_module(f"{package_name}.pipeline_registry")  # the nodes' modules; builds no pipeline
        if tracking_uri:
            mlflow.set_tracking_uri(tracking_uri)
        _BOOTSTRAPPED[key] = tracking_uri or _BOOTSTRAPPED.get(key)


class ProjectBootstrap(WorkerPlugin):
    """Bootstraps the project in every worker process at its start-up (and in workers that join later)."""

    name = "faceparts-project-bootstrap"

    def __init__(self, package_name: str | None, tracking_uri: str | None):
        self.package_name, self.tracking_uri = package_name, tracking_uri

    def setup(self, worker: Any) -> None:
        bootstrap_worker(self.package_name, self.tracking_uri)


def _travels(error: BaseException) -> bool:
    """Whether Dask can send ``error`` and its traceback to the client as they are (what its ``error_message`` tries)."""
    try:
        tblib.pickling_support.install(error, *collect_causes(error))
        dask_pickle.loads(dask_pickle.dumps(error))
        dask_pickle.loads(dask_pickle.dumps(error.__traceback__))
    except Exception:  # noqa: BLE001 - any failure to pickle means it cannot travel
        return False
    return True


def _replace_lost_attempt(node: Node, catalog: DataCatalog) -> None:
    """Remove this run's versioned outputs a killed earlier attempt of this task left (Kedro refuses to overwrite them)."""
    for name in node.outputs:
        dataset = catalog.get(name)
        inner = getattr(dataset, "_dataset", dataset)  # kedro-mlflow wraps some datasets
        get_path, fs = getattr(inner, "_get_save_path", None), getattr(inner, "_fs", None)
        if get_path is None or fs is None or getattr(inner, "_version", None) is None:
            continue
        path = str(get_path())
        if fs.exists(path):
            log.warning("node %s: removing %s, left by an earlier attempt of this run (its worker was lost)", node.name, path)
            fs.rm(path, recursive=True)


def _run_node_distributed(  # noqa: PLR0913
    node: Node,
    catalog: DataCatalog,
    plugins: bytes,
    tracking_uri: str | None,
    package_name: str | None,
    is_async: bool,
    run_id: str | None,
    memory_outputs: list[str],
    *upstream: dict[str, Any],
) -> dict[str, Any]:
    """Run one node on a worker with the session's hooks; return its memory outputs for the tasks that need them.

    An error that cannot travel to the client as itself is replaced by a :class:`WorkerError` (raised
    outside the ``except``, so the unpicklable original is not its context).
    """
    try:
        return _run_node(node, catalog, plugins, tracking_uri, package_name, is_async, run_id, memory_outputs, upstream)
    except Exception as error:
        if _travels(error):
            raise
        log.error("node %s raised an error that cannot be sent as itself; sending its text", node.name)
        portable = WorkerError.of(node.name, error)
    raise portable


def _run_node(  # noqa: PLR0913
    node: Node,
    catalog: DataCatalog,
    plugins: bytes,
    tracking_uri: str | None,
    package_name: str | None,
    is_async: bool,
    run_id: str | None,
    memory_outputs: list[str],
    upstream: tuple[dict[str, Any], ...],
) -> dict[str, Any]:
    bootstrap_worker(package_name, tracking_uri)  # a no-op where the plugin did it
    for results in upstream:
        for name, data in results.items():
            if name in node.inputs:
                catalog[name] = MemoryDataset(data, copy_mode="assign")
    hook_manager = _create_hook_manager()
    for name, plugin in cloudpickle.loads(plugins):
        hook_manager.register(plugin, name=name)
    _replace_lost_attempt(node, catalog)
    task = Task(node=node, catalog=catalog, hook_manager=hook_manager, is_async=is_async, run_id=run_id)
    with ThreadPoolExecutor(1, thread_name_prefix="kedro-node") as thread:  # a clean MLflow run stack per node
        thread.submit(_in_node_thread, task).result()
    return {name: catalog.load(name) for name in memory_outputs}


def _in_node_thread(task: Task) -> None:
    """Run the node with as many numba threads as torch has (numba's count is per thread; torch's, set once, per process)."""
    numba.set_num_threads(max(1, min(torch.get_num_threads(), numba.config.NUMBA_NUM_THREADS)))
    task.execute()


def _executing(dask_worker: Any, keys: set[str]) -> int:
    """How many of ``keys`` are still running on this worker (cancelled ones run to their end)."""
    busy = ("executing", "long-running", "cancelled", "resumed")
    return sum(1 for key, ts in dask_worker.state.tasks.items() if key in keys and ts.state in busy)


class DaskRunner(AbstractRunner):
    """Kedro runner that runs every node as a Dask distributed task.

    ``kedro run --pipelines=segment --runner=faceparts_pipeline.runners.DaskRunner``, optionally
    ``--runner-params "n_workers=2,threads_per_worker=1"`` (local cluster) or
    ``address=tcp://host:8786`` (else ``DASK_SCHEDULER_ADDRESS``) for an existing scheduler.
    """

    def __init__(  # noqa: PLR0913
        self,
        address: str | None = None,
        n_workers: int | None = None,
        threads_per_worker: int | None = None,
        task_threads: int | None = None,
        is_async: bool = False,
        no_workers_timeout: float = 300.0,
        check_s: float = 10.0,
    ):
        """``task_threads``: torch / numba threads per task (default on a local cluster: cores / (workers x threads));
        ``no_workers_timeout``: seconds a scheduler may have no worker before the run fails; ``check_s``: how often
        the scheduler is asked, while nothing finishes."""
        super().__init__(is_async=is_async)
        self._no_workers_timeout, self._check_s = float(no_workers_timeout), float(check_s)
        self._address = address or os.environ.get(ADDRESS_ENV) or None
        if self._address:
            self._shape = None
        else:
            self._shape = cluster_shape(available_cores(), n_workers, threads_per_worker)
        self._task_threads = int(task_threads) if task_threads is not None else None
        self._starting: Future | None = None
        if self._shape is not None:  # start the local cluster now, while Kedro prepares the run (catalog, hooks)
            self._starting = ThreadPoolExecutor(1, thread_name_prefix="dask-start").submit(self._start_local_cluster)
        self.task_stream: list[dict[str, Any]] = []  # the last run's tasks as Dask recorded them (key, worker, ...)

    def _get_executor(self, max_workers: int) -> None:
        return None  # Dask schedules; AbstractRunner's executor loop is not used

    @contextmanager
    def _client(self, bootstrap: ProjectBootstrap) -> Iterator[Client]:
        """A client of the given scheduler or of a new local cluster, its workers bootstrapped and thread-capped."""
        if self._address:
            self._logger.info("DaskRunner: connecting to the scheduler at %s", self._address)
            with Client(self._address) as client:
                if self._task_threads:
                    client.register_plugin(ThreadLimits(self._task_threads))
                client.register_plugin(bootstrap)
                yield client
            return
        if self._starting is None:  # a second run of this runner
            self._starting = ThreadPoolExecutor(1, thread_name_prefix="dask-start").submit(self._start_local_cluster)
        cluster, client = self._starting.result()
        self._starting = None
        with cluster, client:
            client.register_plugin(bootstrap)
            yield client

    def _start_local_cluster(self) -> tuple[LocalCluster, Client]:
        """A local cluster of the runner's shape, its workers' threads capped and the project bootstrapped."""
        workers, threads = self._shape
        task_threads = self._task_threads or max(1, available_cores() // (workers * threads))
        env = dict.fromkeys(THREAD_ENV, str(task_threads))
        self._logger.info(
            "DaskRunner: local cluster of %d worker processes x %d threads, %d torch/numba threads per task",
            workers, threads, task_threads,
        )  # fmt: skip
        cluster = LocalCluster(n_workers=workers, threads_per_worker=threads, processes=True, env=env)
        try:
            client = Client(cluster)
            client.register_plugin(ThreadLimits(task_threads))
            client.register_plugin(ProjectBootstrap(kedro_project.PACKAGE_NAME, None))  # the tracking URI comes later
        except BaseException:
            cluster.close()
            raise
        return cluster, client

    def _run(
        self,
        pipeline: Pipeline,
        catalog: DataCatalog,
        hook_manager: PluginManager | None = None,
        run_id: str | None = None,
    ) -> None:
        """Submit every node with its dependencies, then follow them ``as_completed``."""
        memory = {name for name in pipeline.datasets() if _is_memory(catalog, name)}
        plugins = cloudpickle.dumps(list(hook_manager.list_name_plugin()) if hook_manager else [])
        tracking_uri = _tracking_uri()
        with self._client(ProjectBootstrap(kedro_project.PACKAGE_NAME, tracking_uri)) as client:
            stream = get_task_stream(client)
            try:
                with stream:
                    self._submit_and_follow(client, pipeline, catalog, plugins, tracking_uri, memory, run_id)
            finally:
                self.task_stream = list(stream.data or [])

    def _submit_and_follow(  # noqa: PLR0913
        self,
        client: Client,
        pipeline: Pipeline,
        catalog: DataCatalog,
        plugins: bytes,
        tracking_uri: str | None,
        memory: set[str],
        run_id: str | None,
    ) -> None:
        nodes = pipeline.nodes
        load_counts = Counter(chain.from_iterable(n.inputs for n in nodes))
        dependencies = pipeline.node_dependencies
        consumers = {n: {c for c in nodes if n in dependencies[c]} for n in nodes}
        futures, node_of = {}, {}
        for node in nodes:  # topologically sorted: every dependency is submitted first
            own = {name: catalog.get(name) for name in (*node.inputs, *node.outputs) if name not in memory}
            sub_catalog = DataCatalog(datasets=own)
            for name in node.outputs:
                if name in memory:
                    sub_catalog[name] = MemoryDataset(copy_mode="assign")
            future = client.submit(
                _run_node_distributed,
                node, sub_catalog, plugins, tracking_uri, kedro_project.PACKAGE_NAME, self._is_async, run_id,
                [o for o in node.outputs if o in memory],
                *(futures[d] for d in dependencies[node]),
                key=task_key(node, run_id or str(id(pipeline))),
                pure=False,
            )  # fmt: skip
            futures[node], node_of[future.key] = future, node
        self._logger.info("DaskRunner: %d nodes submitted to %s", len(nodes), client.dashboard_link or client)
        self._follow(client, pipeline, catalog, futures, node_of, consumers, load_counts, memory)

    def _follow(  # noqa: PLR0913
        self,
        client: Client,
        pipeline: Pipeline,
        catalog: DataCatalog,
        futures: dict,
        node_of: dict,
        consumers: dict,
        load_counts: Counter,
        memory: set[str],
    ) -> None:
        done: set[Node] = set()
        free_memory_outputs = pipeline.outputs() & memory
        for future in self._completed(client, futures, node_of):
            node = node_of[future.key]
            if future.status != "finished":
                node = _first_failure(node, futures, pipeline.node_dependencies)
                failed = futures[node]
                cause = failed.exception() if failed.status == "error" else RuntimeError(f"task {failed.status}")
                self._stop(client, futures, done)
                self._suggest_resume_scenario(pipeline, done, catalog)
                raise NodeFailedError(node.name, _avatar_of(node), cause) from cause
            done.add(node)
            self._logger.info("Completed node: %s", node.name)
            self._logger.info("Completed %d out of %d tasks", len(done), len(futures))
            wanted = free_memory_outputs & set(node.outputs)
            if wanted:  # only the pipeline's own memory outputs come back here
                for name, data in future.result().items():
                    if name in wanted:
                        catalog.save(name, data)
            for upstream in [node, *(d for d in pipeline.node_dependencies[node])]:
                if upstream in done and consumers[upstream] <= done:
                    futures[upstream].release()  # Dask may forget its result now
            self._release_datasets(node, catalog, load_counts, pipeline)

    def _completed(self, client: Client, futures: dict, node_of: dict) -> Iterator[Any]:
        """The futures as they finish; every ``check_s`` without one, ask the scheduler whether the run can still end.

        Never an endless wait: a task the scheduler has marked failed while this client still waits
        for it (a lost or unreadable report) fails the run with the scheduler's text of the error, and
        a scheduler without any worker for ``no_workers_timeout`` seconds ends it with a clear error.
        Workers that stop answering are the scheduler's: it drops them after
        ``distributed.scheduler.worker-ttl`` and re-runs their tasks (``allowed-failures``).
        """
        pending, no_workers_since = set(futures.values()), None
        while pending:
            try:
                finished, pending = wait(pending, timeout=self._check_s, return_when="FIRST_COMPLETED")
            except TimeoutError:
                no_workers_since = self._check_progress(client, pending, node_of, no_workers_since)
                continue
            no_workers_since = None
            yield from finished

    def _check_progress(self, client: Client, pending: set, node_of: dict, no_workers_since: float | None) -> float | None:
        """Raise where the scheduler says a pending task erred, or has had no worker too long; return since when none."""
        states = client.run_on_scheduler(_scheduler_states, keys=[f.key for f in pending])
        for future in pending:
            state, exception_text, traceback_text = states.get(future.key, ("forgotten", None, None))
            if state in ("erred", "forgotten") and not future.done():
                wait([future], timeout=self._check_s)  # the report may be on its way
                if not future.done():
                    node = node_of[future.key]
                    text = exception_text or f"the scheduler has the task as '{state}' but never told this client"
                    cause = WorkerError(node.name, "error reported by the scheduler", text, traceback_text or "")
                    raise NodeFailedError(node.name, _avatar_of(node), cause)
        if client.scheduler_info(n_workers=-1).get("workers"):
            return None
        now = time.monotonic()
        if no_workers_since is not None and now - no_workers_since > self._no_workers_timeout:
            waiting = sorted(node_of[f.key].name for f in pending)
            raise RuntimeError(
                f"DaskRunner: the scheduler has had no worker for {now - no_workers_since:.0f} s "
                f"(no_workers_timeout={self._no_workers_timeout:g}); {len(waiting)} nodes never ran, e.g. {waiting[:3]}: "
                "start workers (dask worker <address>) or check why they died (their logs)"
            )
        return no_workers_since or now

    def _stop(self, client: Client, futures: dict, done: set) -> None:
        """Start nothing more, and wait for the nodes already running to finish their saves."""
        remaining = [f for n, f in futures.items() if n not in done and not f.done()]
        client.cancel(remaining)
        keys = {f.key for f in remaining}
        deadline = time.monotonic() + 600
        while keys and time.monotonic() < deadline:
            if not sum(client.run(_executing, keys=keys).values()):
                break
            time.sleep(0.2)


def _scheduler_states(dask_scheduler: Any, keys: list[str]) -> dict[str, tuple[str, str | None, str | None]]:
    """On the scheduler: each key's state, and the error text it holds for an erred one."""
    out = {}
    for key in keys:
        task = dask_scheduler.tasks.get(key)
        if task is not None:
            blame = task.exception_blame or task
            out[key] = (task.state, blame.exception_text, blame.traceback_text)
    return out


def _first_failure(node: Node, futures: dict, dependencies: dict) -> Node:
    """The node whose own error failed ``node``: Dask errs every dependent of a failed task with its error."""
    while True:
        erred = [d for d in dependencies[node] if futures[d].status == "error"]
        if not erred:
            return node
        node = erred[0]


def _tracking_uri() -> str | None:
    """The MLflow tracking URI this process uses (kedro-mlflow resolved it), for the workers to log to.

    A relative sqlite path (``sqlite:///mlflow.db``) is made absolute here: a worker's working directory
    is the one its process started in, not necessarily this process's now.
    """
    uri = mlflow.get_tracking_uri()
    prefix = "sqlite:///"
    if uri and uri.startswith(prefix) and not uri.startswith(prefix + "/"):
        uri = prefix + str(Path(uri[len(prefix) :]).resolve())
    return uri
