"""Project hooks: denormals flushed in every thread, flat MLflow parameters for segment runs, child runs for sweep cells.

kedro-mlflow logs every parameter under its dotted path (``segment.model.k``); sweeps and the
MLflow UI's compare view want the short names the paper uses (``k``, ``eps``, ``min_samples``,
``tau_start`` ...), so they are logged once more, flat.
"""

from __future__ import annotations

from typing import Any

import mlflow
from kedro.framework.hooks import hook_impl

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
