"""One throwaway project for the viewer tests: two tiny demo avatars, synthesized and segmented once."""

from __future__ import annotations

import os
import shutil
import socket
from pathlib import Path

import pytest
import yaml
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project

from tests.pipelines.conftest import PROJECT_ROOT, TINY, TINY_SEGMENT, _merge, end_open_runs

# the environment before any test ran: Kedro's bootstrap_project prepends each project's src/ to PYTHONPATH
# and kedro-mlflow may export settings, which a notebook kernel started later must not inherit
KERNEL_ENV = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"}


def make_project(root: Path) -> Path:
    """This repository's conf/base, pyproject and notebooks with the pipeline tests' tiny parameters in conf/local."""
    root.mkdir(parents=True)
    shutil.copy(PROJECT_ROOT / "pyproject.toml", root)
    (root / "src").mkdir()  # the package itself is the installed one
    shutil.copytree(PROJECT_ROOT / "conf" / "base", root / "conf" / "base")
    shutil.copytree(PROJECT_ROOT / "notebooks", root / "notebooks")
    (root / "conf" / "local").mkdir()
    shutil.copy(PROJECT_ROOT / "conf" / "logging.yml", root / "conf")
    segment = yaml.safe_load((PROJECT_ROOT / "conf" / "base" / "parameters_segment.yml").read_text())["segment"]
    for name, values in {**TINY, "segment": _merge(segment, TINY_SEGMENT)}.items():
        (root / "conf" / "local" / f"parameters_{name}.yml").write_text(yaml.safe_dump({name: values}))
    return root


def run(project: Path, pipeline: str) -> None:
    end_open_runs()  # what an earlier test's run in this process left open would take this run's params
    bootstrap_project(project)
    with KedroSession.create(project_path=project) as session:
        session.run(pipeline_names=[pipeline])


@pytest.fixture(scope="session")
def viewer_project(tmp_path_factory) -> Path:
    """tiny_00 (bearded) and tiny_01 (beardless), synthesized and segmented (use it through ``in_viewer_project``)."""
    project = make_project(tmp_path_factory.mktemp("viewer") / "project")
    with pytest.MonkeyPatch.context() as mp:
        mp.chdir(project)  # the pipeline registry reads the avatar list from the working directory's conf
        mp.setenv("KEDRO_DISABLE_TELEMETRY", "true")
        run(project, "synthesize")
        run(project, "segment")
    return project


@pytest.fixture
def in_viewer_project(viewer_project, monkeypatch) -> Path:
    """The segmented tiny project as the working directory (as `faceparts-pipeline view` is started in it)."""
    monkeypatch.chdir(viewer_project)
    monkeypatch.setenv("KEDRO_DISABLE_TELEMETRY", "true")
    return viewer_project


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])
