"""Every shell command of the README runs as written, through the real CLI, in a throwaway copy of the project.

Commands come from the README's ```bash blocks (every line there must be a known form: an unknown one
fails) and from its inline `make <target>` mentions. The demo avatars' ids and part names are swapped
for the tiny test avatars' by the explicit tables below, and the copy's ``conf/local`` holds the tiny
parameters of the pipeline tests, so the commands themselves stay as written.

- ``kedro run ...`` goes through Kedro's own CLI object (``KedroCLI``, in this process: no start-up
  cost per command), ``faceparts-pipeline ...`` through the installed console-script entry point;
- servers (``kedro viz run``, ``mlflow ui``) are started, waited for until they answer on a free port
  of 127.0.0.1, and terminated;
- ``make <target>`` is expanded with ``make -n`` (the venv set-up skipped) and its recipe's lines are
  run as commands themselves (``MAKE_TARGETS: recipe``), or only dry-run where running it would recurse
  or take long (``dry-run``: ``make test`` runs this very suite, ``make benchmark`` takes minutes).

A command that appears twice runs once.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path

import click
import mlflow
import pytest
import yaml
from kedro.framework.cli.cli import KedroCLI

from tests.pipelines.conftest import TINY, TINY_SEGMENT, TINY_SWEEP, _merge

PROJECT_ROOT = Path(__file__).resolve().parents[1]
README = PROJECT_ROOT / "README.md"
VENV = Path(sys.prefix)

# --- substitutions: README (demo avatars) -> tiny test avatars -------------------------------------------
AVATARS = {"demo_00": "tiny_00", "demo_01": "tiny_01", "demo_04": "tiny_00", "demo_05": "tiny_01"}
# parts the tiny avatars' (3k Gaussians, 4 epochs) segmentation reliably finds stand in for the small ones
SEGMENTS = {"beard": "hair", "mustache": "hair", "left_eyebrow": "clothing"}
SERVER_OPTIONS = {  # + --host/--port
    ("kedro", "viz", "run"): ["--no-browser"],
    ("mlflow", "ui"): ["--workers", "1"],
    ("faceparts-pipeline", "view"): [],
}
MAKE_TARGETS = {
    "demo": "recipe",
    "test": "dry-run",
    "benchmark": "dry-run",
    "viz": "recipe",
    "mlflow": "recipe",
    "view": "recipe",
    "realdata": "dry-run",  # links ../shared/realdata: tests/pipelines/test_real_heads.py runs the real heads
    "realheads": "dry-run",  # segment, swap, evaluate on the real heads: minutes
}
TINY_EVALUATE = {"image_size": 128, "timesteps": 2, "views": {"front": [0.0, 0.0]}, "classes": {"hair": ["hair"]}}
SERVER_TIMEOUT_S = 180
FILES = ("before_after.png", "animation.gif", "ground_truth_check.json")  # a transfer's pictures and check


def readme_commands(text: str) -> list[str]:
    """The lines of the ```bash (sh, shell) blocks, then the inline `make <target>` mentions, in order, each once."""
    lines: list[str] = []
    for block in re.findall(r"^```(?:bash|sh|shell)[ \t]*\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL):
        joined = block.replace("\\\n", " ")  # continued lines are one command
        lines += [line.strip() for line in joined.splitlines() if line.strip() and not line.strip().startswith("#")]
    lines += re.findall(r"`(make [\w.-]+)`", text)
    return list(dict.fromkeys(shlex.join(shlex.split(line, comments=True)) for line in lines))  # comments dropped


def substitute_word(word: str, line: str = "") -> str:
    """One word with the demo avatars' ids and part names swapped for the tiny avatars' (unknown demo ids fail)."""
    for demo in re.findall(r"\bdemo_\d+\b", word):
        if demo not in AVATARS:
            pytest.fail(f"README command {line or word!r}: avatar {demo!r} has no tiny stand-in: add it to AVATARS")
    word = re.sub(r"\bdemo_\d+\b", lambda m: AVATARS[m.group(0)], word)
    return re.sub(r"\b(" + "|".join(SEGMENTS) + r")\b", lambda m: SEGMENTS[m.group(0)], word)


def substitute(line: str) -> list[str]:
    """The command's words (comments dropped), substituted."""
    return [substitute_word(word, line) for word in shlex.split(line, comments=True)]


def substitute_conf(value: object) -> object:
    """A parameter value (e.g. the configured swap transfers) with every string substituted."""
    if isinstance(value, dict):
        return {k: substitute_conf(v) for k, v in value.items()}
    if isinstance(value, list):
        return [substitute_conf(v) for v in value]
    return substitute_word(value) if isinstance(value, str) else value


def program(word: str) -> str:
    """``kedro`` for ``kedro``, ``.venv/bin/kedro`` or this venv's ``bin/kedro``; other paths stay as they are."""
    path = Path(word)
    if path.parent in (Path(".venv/bin"), VENV / "bin"):
        return path.name
    return word


# --- the command forms ----------------------------------------------------------------------------------
def _end_mlflow_runs() -> None:
    """A failed run may still be open on MLflow's stack (kedro-mlflow pushes it once more per save): empty it."""
    for _ in range(10_000):
        if mlflow.active_run() is None:
            return
        try:
            mlflow.end_run()
        except mlflow.exceptions.MlflowException:
            pass


def run_kedro(words: list[str], project: Path) -> None:
    """``kedro ...`` through Kedro's own CLI, as the ``kedro`` script builds it for this project.

    A run on another runner (the DaskRunner) goes through the installed ``kedro`` script in a process of
    its own: MLflow keeps one store per URI string per process, opened in the first project a test ran in,
    and the Dask workers would look for the run in this project's store.
    """
    if any(w.startswith("--runner") for w in words):
        env = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"}
        command = [str(VENV / "bin" / "kedro"), *words[1:]]
        done = subprocess.run(command, cwd=project, capture_output=True, text=True, env=env, check=False)
        assert done.returncode == 0, f"{shlex.join(words)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        return
    _end_mlflow_runs()
    KedroCLI(project_path=project).main(args=words[1:], prog_name="kedro", standalone_mode=False)


def run_project_command(words: list[str], project: Path) -> None:
    """``faceparts-pipeline ...`` through the installed console script's entry point."""
    (script,) = entry_points(group="console_scripts", name="faceparts-pipeline")
    assert (VENV / "bin" / "faceparts-pipeline").exists(), "the console script is not installed: pip install -e ."
    _end_mlflow_runs()
    script.load()(words[1:], standalone_mode=False)


def _free_port() -> int:
    """A free port below the ephemeral range (kedro-viz refuses ports above 49151)."""
    for port in random.Random().sample(range(20_000, 49_000), 200):
        with socket.socket() as sock:
            try:
                sock.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError("no free port in 20000-49000")


def serve(words: list[str], project: Path) -> None:
    """Start a server, wait until it answers HTTP on 127.0.0.1, stop it (its whole process group)."""
    prefix = next(p for p in SERVER_OPTIONS if tuple(words[: len(p)]) == p)
    port = _free_port()
    command = [str(VENV / "bin" / words[0]), *words[1:], *SERVER_OPTIONS[prefix], "--host", "127.0.0.1", "--port", str(port)]
    log = project / f"server_{port}.log"
    with log.open("wb") as out:
        proc = subprocess.Popen(command, cwd=project, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + SERVER_TIMEOUT_S
        while True:
            if proc.poll() is not None:
                pytest.fail(f"{shlex.join(command)} exited with {proc.returncode}:\n{log.read_text()[-3000:]}")
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as response:
                    assert response.status == 200
                    return
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail(f"{shlex.join(command)} did not answer in {SERVER_TIMEOUT_S} s:\n{log.read_text()[-3000:]}")
                time.sleep(0.5)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def run_make(words: list[str], project: Path) -> None:
    """``make <target>``: the recipe from ``make -n`` (venv set-up taken as done), run or only dry-run."""
    assert len(words) == 2, f"expected `make <target>`, found {shlex.join(words)}"
    target = words[1]
    if target not in MAKE_TARGETS:
        pytest.fail(f"`make {target}`: add it to MAKE_TARGETS (recipe: run its lines; dry-run: only expand them)")
    stamp = ["-o", str(VENV / ".installed"), "-o", str(VENV / "bin" / "python")]
    # --no-print-directory: under `make test` (CI) this make is nested and would print "make[1]: Entering directory"
    dry = subprocess.run(
        ["make", "-n", "--no-print-directory", f"VENV={VENV}", *stamp, target],
        cwd=project,
        capture_output=True,
        text=True,
        check=False,
    )
    assert dry.returncode == 0, f"make -n {target}: {dry.stderr}"
    recipe = [line for line in dry.stdout.splitlines() if line.strip()]
    assert recipe, f"make {target} has an empty recipe"
    if MAKE_TARGETS[target] == "recipe":
        for line in recipe:
            dispatch(line, project)


def run_shell(words: list[str], project: Path) -> None:
    """Small shell commands of make recipes (``echo``, ``cat <file>``): they must succeed in the project."""
    subprocess.run(words, cwd=project, check=True, capture_output=True)


def environment(words: list[str], project: Path) -> None:
    """``source .venv/bin/activate``: the test already runs in the project's venv."""
    assert words[1:] == [".venv/bin/activate"], words


FORMS: dict[tuple[str, ...], Callable[[list[str], Path], None]] = {
    ("kedro", "run"): run_kedro,
    ("faceparts-pipeline",): run_project_command,
    ("kedro", "viz", "run"): serve,
    ("mlflow", "ui"): serve,
    ("faceparts-pipeline", "view"): serve,
    ("make",): run_make,
    ("echo",): run_shell,
    ("cat",): run_shell,
    ("source",): environment,
}
DONE: dict[tuple[str, ...], str | None] = {}  # command run -> None, or why it failed


def dispatch(line: str, project: Path) -> None:
    """Run one README command line in ``project`` by its form (longest known prefix); unknown forms fail."""
    words = substitute(line)
    words[0] = program(words[0])
    key = tuple(words)
    if key in DONE:
        if DONE[key] is not None:
            pytest.fail(f"{line!r} failed earlier: {DONE[key]}")
        return
    prefixes = sorted((p for p in FORMS if tuple(words[: len(p)]) == p), key=len, reverse=True)
    if not prefixes:
        pytest.fail(f"README command {line!r}: unknown command form; known: {[' '.join(p) for p in FORMS]} (add a handler)")
    try:
        FORMS[prefixes[0]](words, project)
    except BaseException as exc:
        DONE[key] = f"{type(exc).__name__}: {exc}"
        raise
    DONE[key] = None


# --- the project copy -----------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def readme_project(tmp_path_factory) -> Path:
    """This repository's conf/base, pyproject and Makefile, with the pipeline tests' tiny parameters in conf/local."""
    root = tmp_path_factory.mktemp("readme") / "project"
    root.mkdir()
    for name in ("pyproject.toml", "Makefile"):
        shutil.copy(PROJECT_ROOT / name, root)
    (root / "src").mkdir()  # the package itself is the installed one
    shutil.copytree(PROJECT_ROOT / "conf" / "base", root / "conf" / "base")
    (root / "conf" / "local").mkdir()
    shutil.copy(PROJECT_ROOT / "conf" / "logging.yml", root / "conf")
    conf = PROJECT_ROOT / "conf" / "base"
    base = {n: yaml.safe_load((conf / f"parameters_{n}.yml").read_text())[n] for n in ("segment", "swap", "evaluate")}
    swap = {**base["swap"], "transfers": substitute_conf(base["swap"]["transfers"])}  # the configured ones, on tiny avatars
    local = {
        **TINY,
        "segment": _merge(base["segment"], TINY_SEGMENT),
        "sweep": TINY_SWEEP,
        "swap": swap,
        "evaluate": {**base["evaluate"], **TINY_EVALUATE},
    }
    for name, values in local.items():
        (root / "conf" / "local" / f"parameters_{name}.yml").write_text(yaml.safe_dump({name: values}))
    return root


@pytest.fixture
def project(readme_project, monkeypatch) -> Path:
    """The README project as the working directory, without telemetry."""
    monkeypatch.chdir(readme_project)
    monkeypatch.setenv("KEDRO_DISABLE_TELEMETRY", "true")
    monkeypatch.setenv("DO_NOT_TRACK", "1")
    return readme_project


COMMANDS = readme_commands(README.read_text())


def test_the_readme_shows_each_kind_of_command():
    starts = {line.split()[0].split("/")[-1] + " " + line.split()[1] for line in COMMANDS}
    assert {"kedro run", "faceparts-pipeline swap", "kedro viz", "mlflow ui", "make demo", "make test"} <= starts, starts


@pytest.mark.parametrize("line", COMMANDS, ids=COMMANDS)
def test_readme_command_runs(line, project):
    dispatch(line, project)


def test_kedro_run_refuses_the_comma_form_with_the_working_commands(project):
    params = "swap.source=demo_04,swap.segments=[mustache,left_eyebrow],swap.target=demo_05"
    with pytest.raises(click.BadParameter) as info:  # before anything runs
        run_kedro(["kedro", "run", "--pipelines=swap", "--params", params], project)
    message = info.value.format_message()
    assert "swap.segments=mustache+left_eyebrow" in message
    assert "faceparts-pipeline swap --source demo_04 --segments mustache left_eyebrow --target demo_05" in message


def _versions(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()} if folder.exists() else set()


def test_a_rerun_with_another_n_keeps_the_first_pictures(project):
    for line in ("kedro run --pipelines=synthesize", "kedro run --pipelines=segment"):  # done already by the README's
        dispatch(line, project)
    name = "tiny_00__hair+clothing__tiny_01"
    pictures, models = project / "data" / "08_reporting" / "swaps" / name, project / "data" / "07_model_output" / "swaps" / name
    command = ["swap", "--source", "tiny_00", "--segments", "hair", "clothing", "--target", "tiny_01", "--n"]
    runs = []
    for n in ("1", "1000"):
        earlier = _versions(pictures)
        run_project_command(["faceparts-pipeline", *command, n], project)
        (version,) = _versions(pictures) - earlier
        files = {f: hashlib.sha256((pictures / version / f).read_bytes()).hexdigest() for f in FILES}
        runs.append((version, files))
    (first, first_files), (second, _) = runs
    assert first != second
    assert {f: hashlib.sha256((pictures / first / f).read_bytes()).hexdigest() for f in FILES} == first_files  # kept as it was
    checks = [json.loads((pictures / v / "ground_truth_check.json").read_text()) for v in (first, second)]
    assert [c["n"] for c in checks] == [1, 1000] and [c["version"] for c in checks] == [first, second]
    assert all(c["names"] == ["clothing", "hair"] for c in checks)  # both segments went over
    assert checks[0]["removed"] > checks[1]["removed"] == 0  # n = 1000 keeps every target Gaussian
    assert (models / "point_cloud.ply" / first / "point_cloud.ply").exists()  # the pictures' version is the model output's
