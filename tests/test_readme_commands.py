"""Every shell command of the README and of docs/*.md runs as written, through the real CLI, in a throwaway copy of the project.

Commands come from the ```bash blocks of README.md and of every page of docs/ (every line there must be a
known form: an unknown one fails) and from their inline `make <target>` mentions. The demo avatars' ids and part names are swapped
for the tiny test avatars' by the explicit tables below, and the copy's ``conf/local`` holds the tiny
parameters of the pipeline tests, so the commands themselves stay as written.

- ``kedro run ...`` goes through Kedro's own CLI object (``KedroCLI``, in this process: no start-up
  cost per command), ``faceparts-pipeline ...`` through the installed console-script entry point;
- servers (``kedro viz run``, ``mlflow ui``) are started, waited for until they answer on a free port
  of 127.0.0.1, and terminated;
- ``make <target>`` is expanded with ``make -n`` (the venv set-up skipped) and its recipe's lines are
  run as commands themselves (``MAKE_TARGETS: recipe``), or only dry-run where running it would recurse
  or take long (``dry-run``: ``make test`` runs this very suite, ``make benchmark`` takes minutes);
- ``jupyter execute notebooks/...`` runs the notebook in the copy (after the pipelines it reads) with the
  installed ``jupyter`` and checks the executed copy it writes;
- ``python3 -m venv .venv`` runs as written, in the copy;
- ``KEDRO_ENV=realheads|testbed kedro run ...`` (the LAM heads) and ``python benchmarks/<name>.py`` are
  *checked*, not run (:func:`check_env_run`, :func:`check_benchmark`: the copy has no LAM heads, and a
  benchmark measures for minutes);
- ``pip install ...`` is *checked*, not run: it would change the environment this suite runs in, and
  PyTorch's wheel indexes need the network. Every extra it names must be in ``pyproject.toml``, every
  requirements file in the repository, every bare package a dependency of ``pyproject.toml``, and an
  ``--index-url`` one of PyTorch's (``/whl/cpu`` or ``/whl/cu<NNN>``).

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
import tomllib
import urllib.request
from collections.abc import Callable
from importlib.metadata import entry_points
from pathlib import Path

import click
import mlflow
import pytest
import yaml
from kedro.framework.cli.cli import KedroCLI
from packaging.requirements import Requirement

from tests.pipelines.conftest import TINY, TINY_SEGMENT, TINY_SWEEP, _merge

PROJECT_ROOT = Path(__file__).resolve().parents[1]
README = PROJECT_ROOT / "README.md"
DOCS = sorted((PROJECT_ROOT / "docs").glob("*.md"))
PYPROJECT = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())
VENV = Path(sys.prefix)
README_MAX_LINES = 250
RUN_TIMEOUT_S = 900  # a command run in a process of its own that takes longer fails instead of hanging the suite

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
    "lint": "dry-run",  # CI runs it itself (.ci/run), on the repository rather than this copy
    "js": "dry-run",  # npm ci of js/: make test runs it before this suite
}
TORCH_INDEX = re.compile(r"https://download\.pytorch\.org/whl/(cpu|cu\d+)")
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
        done = subprocess.run(command, cwd=project, capture_output=True, text=True, env=env, check=False, timeout=RUN_TIMEOUT_S)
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


def run_notebook(words: list[str], project: Path) -> None:
    """``jupyter execute notebooks/<nb>.ipynb --output=<name>``: after the pipelines it reads, with the installed jupyter."""
    for line in ("kedro run --pipelines=synthesize", "kedro run --pipelines=segment"):  # what the notebook loads
        dispatch(line, project)
    outputs = [w.split("=", 1)[1] for w in words if w.startswith("--output=")]
    assert len(outputs) == 1, f"{shlex.join(words)}: expected one --output=<name> (the executed copy to look at)"
    notebooks = [Path(w) for w in words[2:] if w.endswith(".ipynb")]
    assert len(notebooks) == 1 and (PROJECT_ROOT / notebooks[0]).exists(), f"{shlex.join(words)}: no such notebook"
    env = {**os.environ, "KEDRO_DISABLE_TELEMETRY": "true"}
    command = [str(VENV / "bin" / "jupyter"), *words[1:]]
    done = subprocess.run(command, cwd=project, capture_output=True, text=True, env=env, check=False, timeout=RUN_TIMEOUT_S)
    assert done.returncode == 0, f"{shlex.join(words)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    executed = json.loads((project / notebooks[0].parent / f"{outputs[0]}.ipynb").read_text())
    cells = [c for c in executed["cells"] if c["cell_type"] == "code"]
    assert cells and all(c.get("execution_count") for c in cells), "the executed copy has cells that did not run"
    assert not [o for c in cells for o in c["outputs"] if o["output_type"] == "error"]


def create_venv(words: list[str], project: Path) -> None:
    """``python3 -m venv .venv``, as written, in the copy."""
    assert words[1:] == ["-m", "venv", ".venv"], words
    subprocess.run(words, cwd=project, check=True, capture_output=True, timeout=RUN_TIMEOUT_S)
    assert (project / ".venv" / "bin" / "python").exists()


def _declared(name: str) -> bool:
    """Whether ``name`` is a dependency (or an extra's) in pyproject.toml."""
    project = PYPROJECT["project"]
    declared = [*project["dependencies"], *(d for deps in project["optional-dependencies"].values() for d in deps)]
    return any(Requirement(d).name.lower() == name.lower() for d in declared)


def check_pip(words: list[str], project: Path) -> None:
    """``pip install ...``, checked against the repository's own files (see the module docstring for why not run)."""
    assert words[1] == "install", f"{shlex.join(words)}: only `pip install` is a known form"
    args, flags = iter(words[2:]), {"--no-deps", "--require-hashes", "--quiet", "-q", "--upgrade"}
    index = None
    for arg in args:
        if arg in flags:
            continue
        if arg == "--index-url":
            index = next(args)
            assert TORCH_INDEX.fullmatch(index), f"{shlex.join(words)}: --index-url {index} is not one of PyTorch's"
        elif arg == "-e":
            spec = next(args)
            match = re.fullmatch(r"\.(?:\[([\w,-]+)\])?", spec)
            assert match, f"{shlex.join(words)}: expected -e . or -e .[extra,...], found {spec}"
            extras = set(filter(None, (match.group(1) or "").split(",")))
            missing = extras - set(PYPROJECT["project"]["optional-dependencies"])
            assert not missing, f"{shlex.join(words)}: pyproject.toml has no extra {sorted(missing)}"
        elif arg == "-r":
            path = next(args)
            assert (PROJECT_ROOT / path).is_file(), f"{shlex.join(words)}: no {path} in the repository"
        else:
            requirement = Requirement(arg)
            assert _declared(requirement.name), f"{shlex.join(words)}: {requirement.name} is not a dependency in pyproject.toml"
    if index is not None:
        assert [w for w in words[2:] if not w.startswith("-") and w != index] == ["torch"], "an --index-url is for torch alone"


REAL_HEAD_ENVS = ("realheads", "testbed")  # conf environments of the LAM heads, which the copy does not hold


def check_env_run(words: list[str], project: Path) -> None:
    """``KEDRO_ENV=<env> kedro run --pipelines=<names> ...`` on the real heads: *checked*, not run (the copy holds no
    LAM heads, and on them a run takes minutes to hours; tests/pipelines/test_real_heads.py and tests/testbed run
    them): the environment exists, the project's registry builds under it (its avatars parsed through the settings
    dataclasses), and every pipeline named is in it."""
    env = words[0].split("=", 1)[1]
    assert words[1:3] == ["kedro", "run"], f"{shlex.join(words)}: expected KEDRO_ENV=<env> kedro run ..."
    assert env in REAL_HEAD_ENVS and (project / "conf" / env).is_dir(), f"{shlex.join(words)}: no conf/{env} environment"
    command = [str(VENV / "bin" / "kedro"), "registry", "list"]
    environ = {**os.environ, "KEDRO_ENV": env, "KEDRO_DISABLE_TELEMETRY": "true"}
    done = subprocess.run(command, cwd=project, capture_output=True, text=True, env=environ, check=False, timeout=RUN_TIMEOUT_S)
    assert done.returncode == 0, f"KEDRO_ENV={env} kedro registry list failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    listed = set(re.findall(r"^- (\S+)$", done.stdout, flags=re.MULTILINE))
    named = [n for w in words if w.startswith("--pipelines=") for n in w.split("=", 1)[1].split(",")]
    assert named and set(named) <= listed, f"{shlex.join(words)}: pipelines {named}, the registry has {sorted(listed)}"


def check_benchmark(words: list[str], project: Path) -> None:
    """``python benchmarks/<name>.py [options]``: *checked*, not run (a benchmark takes minutes and measures; it
    is not a test): the script exists, its ``--help`` runs, and every option shown is one it takes."""
    script = PROJECT_ROOT / words[1]
    assert script.parent == PROJECT_ROOT / "benchmarks" and script.is_file(), f"{shlex.join(words)}: no such benchmark"
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, check=False, timeout=300)
    assert done.returncode == 0, f"{words[1]} --help failed:\n{done.stderr[-3000:]}"
    options = [w.split("=", 1)[0] for w in words[2:] if w.startswith("--")]
    assert all(o in done.stdout for o in options), f"{shlex.join(words)}: {words[1]} --help names none of {options}"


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
    ("jupyter", "execute"): run_notebook,
    ("python3", "-m", "venv"): create_venv,
    ("pip",): check_pip,
    ("python",): check_benchmark,
    **{(f"KEDRO_ENV={env}",): check_env_run for env in REAL_HEAD_ENVS},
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
    for env in REAL_HEAD_ENVS:  # only checked here (check_env_run): the copy has no LAM heads
        shutil.copytree(PROJECT_ROOT / "conf" / env, root / "conf" / env)
    shutil.copytree(PROJECT_ROOT / "notebooks", root / "notebooks")
    (root / "js").mkdir()  # what the Makefile's js target reads (make -n test names it)
    for name in ("package.json", "package-lock.json"):
        shutil.copy(PROJECT_ROOT / "js" / name, root / "js")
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


README_COMMANDS = readme_commands(README.read_text())
DOC_COMMANDS = {doc.name: readme_commands(doc.read_text()) for doc in DOCS}
COMMANDS = list(dict.fromkeys([*README_COMMANDS, *(line for lines in DOC_COMMANDS.values() for line in lines)]))


def test_the_readme_shows_each_kind_of_command():
    starts = {line.split()[0].split("/")[-1] + " " + line.split()[1] for line in README_COMMANDS}
    assert {"kedro run", "faceparts-pipeline swap", "kedro viz", "mlflow ui", "make demo", "make test"} <= starts, starts


def test_the_readme_is_short_and_the_docs_show_commands():
    lines = len(README.read_text().splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines; keep it to {README_MAX_LINES} and move reference to docs/"
    assert DOCS and any(DOC_COMMANDS.values()), "docs/*.md show no ```bash commands"
    assert any("--runner-params" in line for line in COMMANDS), "--runner-params must be shown in a tested ```bash block"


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


# --- commands shown as ```text: run by the tests named here, not by this one ----------------------------
# A ```text block shows commands that need what this copy cannot hold (other hosts, the LAM heads, a browser
# by hand); each line's form names the test that runs it, and that test must still say so.
SHOWN_ELSEWHERE = {
    "dask scheduler": ("tests/runners/dask_cases.py", "LocalCluster("),  # a LocalCluster stands in for the hosts
    "dask worker": ("tests/runners/dask_cases.py", "LocalCluster("),
    "DASK_SCHEDULER_ADDRESS=": ("tests/runners/dask_cases.py", "address=cluster.scheduler_address"),
    "kedro run --pipelines=segment --runner=faceparts_pipeline.runners.DaskRunner --runner-params address=": (
        "tests/runners/dask_cases.py",
        "address=cluster.scheduler_address",
    ),
    "faceparts-pipeline export": ("tests/pipelines/test_lam_export.py", '"export"'),
    "mkdir -p /tmp/lam_view": ("tests/lam/test_lam_renderer.py", "lam_renderer_page.html"),
    "cp ": ("tests/lam/test_lam_renderer.py", "lam_renderer_page.html"),
    "python3 -m http.server": ("tests/lam/test_lam_renderer.py", "http.server"),
    "js/node_modules/.bin/splat-transform": ("tests/test_splat_tools.py", "splat-transform"),
    "'PYTHONPATH=$PWD/src' .venv/bin/python -m pytest": (".ci/run", "make test"),  # the suite itself
}


def text_commands(text: str) -> list[str]:
    """The lines of the ```text blocks that are commands (not comments, not output)."""
    lines: list[str] = []
    for block in re.findall(r"^```text[ \t]*\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL):
        lines += [line.strip() for line in block.replace("\\\n", " ").splitlines() if line.strip() and line[0] != "#"]
    return [shlex.join(shlex.split(line, comments=True)) for line in lines]


@pytest.mark.parametrize("doc", [README, *DOCS], ids=lambda p: p.name)
def test_every_command_shown_as_text_is_run_by_a_named_test(doc):
    for line in text_commands(doc.read_text()):
        forms = [form for form in SHOWN_ELSEWHERE if line.startswith(form)]
        assert forms, f"{doc.name}: {line!r} shown as text, run by no test: show it as ```bash or add it to SHOWN_ELSEWHERE"
        path, says = SHOWN_ELSEWHERE[forms[0]]
        assert says in (PROJECT_ROOT / path).read_text(), f"{doc.name}: {line!r}: {path} no longer contains {says!r}"
