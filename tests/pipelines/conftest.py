"""A throwaway copy of this Kedro project (real conf, tiny parameters) to run pipelines in."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import mlflow
import pytest
import yaml
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project
from mlflow.tracking import MlflowClient

PROJECT_ROOT = Path(__file__).resolve().parents[2]
TINY = {
    "synthesize": {"count": 2, "prefix": "tiny_", "gaussians_per_avatar": 3000, "timesteps": 4, "seed": 11},
    "render": {
        "image_size": 48,
        "distance": 3.2,
        "views": {"front": [0.0, 0.0], "side": [90.0, 0.0]},
        "sheet_timesteps": 2,
        "animation": {"image_size": 40, "view": [25.0, 5.0]},
    },
}
TINY_SWEEP = {
    "avatars": ["tiny_00"],
    "k": [2, 3],
    "min_samples": 5,
    "variants": {  # the project's clustering with its region split, and the paper's DBSCAN at one eps
        "surface_split": {"split": True},
        "paper": {"method": "dbscan", "eps": [0.006], "noise": "drop", "whole_pieces": False, "split": False},
    },
    "training": {"epochs": 2},
}
TINY_SEGMENT = {  # merged over conf/base/parameters_segment.yml
    "model": {"k": 3, "hash_grid": {"num_levels": 8, "log2_table_size": 14, "min_res": 8, "max_res": 256}},
    "training": {"epochs": 4, "batch_size": 1024},
    "dbscan": {"eps": "auto", "min_samples": 5},
}


def _merge(base: dict, override: dict) -> dict:
    out = dict(base)
    for key, value in override.items():
        out[key] = _merge(base.get(key, {}), value) if isinstance(value, dict) else value
    return out


@pytest.fixture
def project(tmp_path, monkeypatch) -> Path:
    """A project folder with this repository's conf/base and pyproject, and tiny demo parameters."""
    root = tmp_path / "project"
    root.mkdir()
    shutil.copy(PROJECT_ROOT / "pyproject.toml", root)
    (root / "src").mkdir()  # the package itself is the installed one
    shutil.copytree(PROJECT_ROOT / "conf" / "base", root / "conf" / "base")
    (root / "conf" / "local").mkdir()
    shutil.copy(PROJECT_ROOT / "conf" / "logging.yml", root / "conf")
    segment = yaml.safe_load((PROJECT_ROOT / "conf" / "base" / "parameters_segment.yml").read_text())["segment"]
    for name, values in {**TINY, "segment": _merge(segment, TINY_SEGMENT), "sweep": TINY_SWEEP}.items():
        (root / "conf" / "local" / f"parameters_{name}.yml").write_text(yaml.safe_dump({name: values}))
    monkeypatch.chdir(root)
    monkeypatch.setenv("KEDRO_DISABLE_TELEMETRY", "true")
    return root


def tracking_client() -> MlflowClient:
    """The store the last run wrote to (MLflow keeps one store per URI for the whole process)."""
    return MlflowClient(tracking_uri=mlflow.get_tracking_uri())


def latest_run(client: MlflowClient, name: str):
    """The newest top-level run called ``name`` in the project's experiment."""
    experiment = client.get_experiment_by_name("faceparts_pipeline")
    runs = client.search_runs(
        [experiment.experiment_id], filter_string=f"attributes.run_name = '{name}'", order_by=["start_time DESC"]
    )
    return next(r for r in runs if "mlflow.parentRunId" not in r.data.tags)


def end_open_runs() -> None:
    """Empty MLflow's stack of active runs before a pipeline runs in this process: a failed run of an earlier test (in
    another store) may still be open, and kedro-mlflow's datasets push the pipeline's run once more onto it per save."""
    for _ in range(10_000):
        if mlflow.active_run() is None:
            break
        try:
            mlflow.end_run()  # pops the run first, then marks it finished in its store
        except mlflow.exceptions.MlflowException:
            pass


@pytest.fixture
def run_pipeline(project) -> Callable[..., dict]:
    """Run a registered pipeline of the project copy through a real KedroSession."""

    def run(name: str, **runtime_params) -> dict:
        end_open_runs()
        bootstrap_project(project)
        with KedroSession.create(project_path=project, runtime_params=runtime_params or None) as session:
            return session.run(pipeline_names=[name])

    return run
