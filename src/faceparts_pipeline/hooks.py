"""Project hooks: denormals flushed in every thread, kedro-mlflow's parameters in batches, flat MLflow parameters for
segment runs, child runs for sweep cells.

kedro-mlflow logs every parameter under its dotted path (``segment.model.k``); sweeps and the
MLflow UI's compare view want the short names the paper uses (``k``, ``eps``, ``min_samples``,
``tau_start`` ...), so they are logged once more, flat.
"""

from __future__ import annotations

import threading
from typing import Any

import mlflow
from kedro.framework.hooks import hook_impl
from kedro_mlflow.framework.hooks.mlflow_hook import MAX_PARAM_VAL_LENGTH, MlflowHook
from mlflow.exceptions import MlflowException

from faceparts_pipeline.project_config import configured_avatar_ids, load_parameters, run_env
from faceparts_pipeline.segment.train import flush_denormals


def flat_segment_params(segment: dict[str, Any]) -> dict[str, Any]:
    """The segment parameters under their short names."""
    flat: dict[str, Any] = {"timestep": segment.get("timestep")}
    model = dict(segment.get("model", {}))
    flat.update({f"hash_{k}": v for k, v in model.pop("hash_grid", {}).items()})
    flat.update({("model_seed" if k == "seed" else k): v for k, v in model.items()})
    flat.update({("training_seed" if k == "seed" else k): v for k, v in segment.get("training", {}).items()})
    flat.update(segment.get("dbscan", {}))
    return flat


class DenormalsHook:
    """Flush denormal floats in every thread of the run: set when the session starts, before torch's and
    numba's thread pools exist, so that all their threads inherit it (:func:`flush_denormals` says why)."""

    @hook_impl
    def after_context_created(self, context: Any) -> None:
        flush_denormals()


class BatchedMlflowHook(MlflowHook):
    """kedro-mlflow's hook, sending each node's parameters to MLflow in one ``log_params`` call.

    kedro-mlflow logs a node's parameters one ``mlflow.log_param`` at a time; against the SQLite store each is a
    transaction that reloads the run (8-10 ms here), and a 3-avatar tiny segment run makes about 900 of them (that run
    took 29.3 s with them, 21.6 s batched).
    Here they are gathered per node and sent once, leaving out those already sent to the run with the same value (MLflow
    would accept them again unchanged); a changed value still reaches MLflow, which refuses it as before. Where the
    batch loses a race with another process logging to the run, the node's parameters go one at a time. Long values
    keep kedro-mlflow's own ``long_params_strategy``. Registered in ``settings.HOOKS`` in place of the plugin's.
    """

    def __init__(self) -> None:
        super().__init__()
        self._gathering = threading.local()  # a node's parameters, per thread (threaded runners run nodes at once)
        self._sent: dict[tuple[str, str], str] = {}  # (run id, name) -> value already logged

    def __getstate__(self) -> dict[str, Any]:  # the Dask runner ships the session's hooks to its workers
        return {k: v for k, v in self.__dict__.items() if k != "_gathering"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._gathering = threading.local()

    @hook_impl
    def before_node_run(self, node: Any, catalog: Any, inputs: dict[str, Any], is_async: bool) -> None:
        self._gathering.params = {}
        try:
            super().before_node_run(node, catalog, inputs, is_async)
            params, run = self._gathering.params, mlflow.active_run()
        finally:
            self._gathering.params = None
        if not params or run is None:
            return
        fresh = {k: v for k, v in params.items() if self._sent.get((run.info.run_id, k)) != v}
        if not fresh:
            return
        try:
            mlflow.log_params(fresh)
        except MlflowException:
            # Dask workers log the same shared parameters (``params:render``) to one run at once: MLflow's batch reads
            # the run's params, then inserts, and fails whole where another worker inserted a key in between (UNIQUE
            # constraint, seen in CI). Its one-at-a-time path, the plugin's own, accepts an equal value logged
            # meanwhile and refuses a changed one, as before.
            for k, v in fresh.items():
                mlflow.log_param(k, v)
        self._sent.update({(run.info.run_id, k): v for k, v in fresh.items()})

    def _log_param(self, name: str, value: Any) -> None:
        gathering = getattr(self._gathering, "params", None)
        if gathering is None or len(str(value)) > MAX_PARAM_VAL_LENGTH:
            return super()._log_param(name, value)
        gathering[name] = str(value)
        return None


class FlatMlflowParamsHook:
    """Log the segment parameters flat into the run kedro-mlflow opened."""

    @hook_impl
    def before_pipeline_run(self, run_params: dict[str, Any], pipeline: Any, catalog: Any) -> None:
        if "params:segment" not in pipeline.inputs() or mlflow.active_run() is None:
            return
        params = catalog.load("params:segment")
        mlflow.log_params({k: str(v) for k, v in flat_segment_params(params).items()})


class SweepRunsHook:
    """Each row a sweep node returns becomes an MLflow child run of the pipeline's run."""

    @hook_impl
    def after_node_run(self, node: Any, outputs: dict[str, Any]) -> None:
        if not node.name.endswith("sweep_cells") or mlflow.active_run() is None:
            return
        cells = next(v for k, v in outputs.items() if k.endswith("sweep_cells"))
        known = ("avatar", "k", "variant", "eps", "min_samples", "method", "noise", "split", "epochs")
        param_columns = [c for c in known if c in cells]
        for row in cells.to_dict("records"):
            name = f"{row['avatar']} k={row['k']} {row.get('variant', '')} eps={row['eps']} min_samples={row['min_samples']}"
            with mlflow.start_run(nested=True, run_name=name):
                mlflow.log_params({c: row[c] for c in param_columns})
                mlflow.log_metrics({c: float(v) for c, v in row.items() if c not in param_columns})


class AvatarEnvHook:
    """Refuse a run whose ``--env`` lists other avatars than the pipelines were built for.

    Kedro builds the pipelines (one namespace per avatar) before it knows ``--env``, so the avatar
    list comes from ``KEDRO_ENV``; a run with only ``--env`` would silently run the wrong avatars.
    """

    @hook_impl
    def after_context_created(self, context: Any) -> None:
        built_env = run_env()
        if context.env in (None, built_env):
            return
        built = configured_avatar_ids(load_parameters(context.project_path, built_env))
        wanted = configured_avatar_ids(dict(context.params))
        if built != wanted:
            raise ValueError(
                f"the pipelines were built for the avatars of conf env '{built_env}' ({built}), but --env {context.env} "
                f"lists {wanted}: run `KEDRO_ENV={context.env} kedro run ...` instead of `kedro run --env {context.env}`"
            )
