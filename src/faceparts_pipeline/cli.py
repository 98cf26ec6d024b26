"""Project commands: ``swap`` (one transfer, several segments), ``view`` (the 3D web viewer) and Kedro's ``run``
with a clearer ``--params`` error.

Kedro reads ``<package>.cli``: the commands of its ``cli`` group join (and override) ``kedro``'s
project commands, so ``kedro swap ...`` works too, and ``run`` is what ``kedro run``,
``faceparts-pipeline`` and ``python -m faceparts_pipeline`` execute.

Kedro's ``--params`` splits at every comma, so a list such as ``swap.segments=[mustache,left_eyebrow]``
never reaches the project; ``run`` here says so and prints the two forms that work:
``swap.segments=mustache+left_eyebrow`` and ``faceparts-pipeline swap --segments mustache left_eyebrow``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import click
from kedro.framework.cli.project import run as _kedro_run
from kedro.framework.cli.utils import _split_params, env_option
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project
from kedro.utils import find_kedro_project

from faceparts_pipeline.swap.plan import PROJECT_COMMAND, split_segments, swap_command_line

PROG = PROJECT_COMMAND


def comma_split_hint(value: str) -> str | None:
    """Why a ``--params`` string fails Kedro's split at commas, with the commands that work; None when it parses."""
    items = [item.strip() for item in value.split(",") if item.strip()]
    pairs: dict[str, str] = {}
    broken_key: str | None = None
    broken_value: list[str] = []
    last_key = ""
    for item in items:
        if "=" in item:
            key, _, val = item.partition("=")
            pairs[key.strip()] = val.strip()
            if broken_key is None:
                last_key = key.strip()
        elif broken_key is None:
            if not pairs:
                return None  # nothing before it: Kedro's own message says it all
            broken_key = last_key
            broken_value = [pairs[broken_key], item]
        else:
            broken_value.append(item)
    if broken_key is None:
        return None
    written = f"{broken_key}={','.join(broken_value)}"
    head = (
        f"Kedro's --params splits at every comma, so `{written}` arrived as `{broken_key}={broken_value[0]}` "
        f"and the stray item(s) {', '.join(f'`{v}`' for v in broken_value[1:])}."
    )
    if broken_key != "swap.segments":
        return f"{head} Pass a list value in conf/local/parameters.yml (or parameters_<pipeline>.yml) instead."
    segments = split_segments(broken_value)
    joined = ",".join(f"{k}={'+'.join(segments) if k == 'swap.segments' else v}" for k, v in pairs.items())
    return (
        f"{head} Join several segments with '+':\n"
        f'  kedro run --pipelines=swap --params "{joined}"\n'
        f"or use the project command:\n  {swap_command_line(pairs, segments)}"
    )


def split_params(ctx: click.Context, param: click.Parameter, value: Any) -> Any:
    """Kedro's ``--params`` parser, failing with :func:`comma_split_hint` where it would cut a list at its commas."""
    if isinstance(value, str):
        hint = comma_split_hint(value)
        if hint:
            raise click.BadParameter(hint, ctx=ctx, param=param)
    return _split_params(ctx, param, value)


def _run_command() -> click.Command:
    """Kedro's own ``run`` command, its ``--params`` parsed by :func:`split_params`."""
    command = copy.copy(_kedro_run)
    command.params = [copy.copy(p) for p in _kedro_run.params]
    options = [p for p in command.params if p.name == "params"]
    if len(options) != 1:
        raise RuntimeError("kedro's run command has no --params option any more: update faceparts_pipeline.cli")
    options[0].callback = split_params
    return command


@click.group(name=PROG)
def cli() -> None:
    """faceparts-pipeline: `run` the Kedro pipelines (the default command), `swap` parts between avatars, `view` them in 3D."""


run = _run_command()
cli.add_command(run, "run")


class _SegmentsCommand(click.Command):
    """A command whose ``--segments`` takes every value up to the next option (``--segments a b``)."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        out, greedy = [], False
        for arg in args:
            if arg == "--segments":
                greedy = True
                continue
            if arg.startswith("-"):
                greedy = False
            out += ["--segments", arg] if greedy else [arg]
        return super().parse_args(ctx, out)


@cli.command(cls=_SegmentsCommand)
@click.option("--source", required=True, help="Avatar the segments come from (an id under `avatars`).")
@click.option(
    "--segments",
    multiple=True,
    required=True,
    help="Segment names or ids, several after one --segments (`--segments mustache left_eyebrow`; `a+b` works too).",
)
@click.option("--target", required=True, help="Avatar that receives them.")
@click.option("--strategy", type=click.Choice(["replacement", "overlap"]), default=None, help="Default: swap.strategy.")
@click.option(
    "--n",
    "n",
    type=click.IntRange(min=0),
    default=None,
    help="replacement: more than n segment Gaussians in a triangle drop the target's own.",
)
@click.option(
    "--o",
    "o",
    type=click.FloatRange(0.0, 1.0),
    default=None,
    help="overlap: opacity factor of the target's Gaussians in receiving triangles.",
)
@click.option(
    "--hair-transplant", is_flag=True, default=None, help="Also move the target mesh under the segment to the source's shape."
)
@click.option(
    "--timestep", type=click.IntRange(min=0), default=None, help="Timestep of the global PLY for viewers (default: neutral)."
)
@env_option
@click.option("--params", type=click.UNPROCESSED, default="", callback=split_params, help="Other parameters, as for `kedro run`.")
def swap(
    source: str,
    segments: tuple[str, ...],
    target: str,
    strategy: str | None,
    n: int | None,
    o: float | None,
    hair_transplant: bool | None,
    timestep: int | None,
    env: str | None,
    params: dict[str, Any],
) -> dict[str, Any]:
    """Transplant SEGMENTS of SOURCE onto TARGET: `kedro run --pipelines=swap` with these as `swap.*` parameters."""
    names = split_segments(segments)
    if not names:
        raise click.BadParameter("expected at least one segment name or id", param_hint="--segments")
    chosen = {"strategy": strategy, "n": n, "o": o, "hair_transplant": hair_transplant, "timestep": timestep}
    runtime = dict(params or {})
    runtime["swap"] = {
        **(runtime.get("swap") or {}),
        "source": source,
        "segments": names,
        "target": target,
        **{k: v for k, v in chosen.items() if v is not None},
    }
    project_path = find_kedro_project(Path.cwd())
    if project_path is None:
        raise click.UsageError(f"no Kedro project here ({Path.cwd()}): run `{PROG} swap` inside the project folder")
    bootstrap_project(project_path)
    with KedroSession.create(project_path=project_path, env=env, runtime_params=runtime) as session:
        return session.run(pipeline_names=["swap"])


@cli.command()
@click.option("--host", default="127.0.0.1", show_default=True, help="Address to serve on (0.0.0.0: every interface).")
@click.option("--port", type=click.IntRange(1, 65535), default=8080, show_default=True, help="Port of the page.")
@click.option("--avatar", default=None, help="Avatar shown first (an id under `avatars`, or swap_<transfer>).")
@env_option
def view(host: str, port: int, avatar: str | None, env: str | None) -> None:
    """Serve the 3D viewer of this project's avatars, segments and transfers at http://HOST:PORT (Ctrl-C stops it)."""
    import time  # noqa: PLC0415

    from faceparts_pipeline.viewer import ViewerError, start  # noqa: PLC0415  (viser loads only for this command)

    project_path = find_kedro_project(Path.cwd())
    if project_path is None:
        raise click.UsageError(f"no Kedro project here ({Path.cwd()}): run `{PROG} view` inside the project folder")
    try:
        server, _ = start(project_path, host, port, env, avatar)
    except ViewerError as exc:
        raise click.ClickException(str(exc)) from exc
    click.echo(f"faceparts-pipeline viewer: http://{host}:{server.get_port()} (Ctrl-C to stop)")
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()


def _transfer_target(avatar: str) -> str | None:
    """The target of an edited avatar ``swap_<source>__<segments>__<target>`` (the swap pipeline's names), else None."""
    parts = avatar.removeprefix("swap_").split("__") if avatar.startswith("swap_") else []
    return parts[-1] if len(parts) == 3 else None


@cli.command()
@click.argument("avatar")
@click.option(
    "--out",
    "out",
    required=True,
    type=click.Path(dir_okay=False),
    help="The LAM archive to write (a .zip: LAM's renderer needs the name).",
)
@click.option(
    "--lam",
    "lam",
    default=None,
    type=click.Path(exists=True),
    help="The LAM archive (.zip or folder) whose topology AVATAR is on. Default: AVATAR's own, or a transfer's target's.",
)
@click.option("--name", default=None, help="The avatar's folder inside the zip. Default: the --out file's name.")
@env_option
def export(avatar: str, out: str, lam: str | None, name: str | None, env: str | None) -> None:
    """Write AVATAR (an id under `avatars`, or swap_<transfer>) as a LAM archive that LAM's web renderer animates."""
    from faceparts_pipeline.atomic import atomic_write_bytes  # noqa: PLC0415
    from faceparts_pipeline.errors import AvatarInputError  # noqa: PLC0415
    from faceparts_pipeline.formats.avatar_folder import lam_archive_bytes  # noqa: PLC0415
    from faceparts_pipeline.lam.export import write_lam  # noqa: PLC0415

    target = Path(out)
    if target.suffix.lower() != ".zip":
        raise click.BadParameter(f"expected a .zip path (LAM's renderer reads <name>.zip), found {out!r}", param_hint="--out")
    if target.exists() and target.is_dir():
        raise click.BadParameter(f"{out} is a folder: expected the path of the .zip to write", param_hint="--out")
    project_path = find_kedro_project(Path.cwd())
    if project_path is None:
        raise click.UsageError(f"no Kedro project here ({Path.cwd()}): run `{PROG} export` inside the project folder")
    bootstrap_project(project_path)
    with KedroSession.create(project_path=project_path, env=env) as session:
        catalog = session.load_context().catalog
        try:
            table, rig = catalog.load(f"{avatar}.point_cloud"), catalog.load(f"{avatar}.rig")
            if lam is not None:
                source = {"source": lam, "data": lam_archive_bytes(lam)}
            else:
                owner = _transfer_target(avatar) or avatar
                source = catalog.load(f"{owner}.lam_source")
                if source is None:
                    raise click.UsageError(
                        f"{avatar}: no LAM archive found for {owner} (data/01_raw/avatars/{owner}/*.zip); "
                        "pass --lam <the LAM archive it is on>"
                    )
            if rig is None:
                raise AvatarInputError(
                    avatar, "rig", "expected a rigged avatar (a LAM head or an edit of one), found a plain 3DGS one"
                )
            data = write_lam(table, rig, source["data"], source["source"], name=name or target.stem)
        except AvatarInputError as exc:
            raise click.ClickException(str(exc)) from exc
    try:
        atomic_write_bytes(target, data)
    except OSError as exc:
        raise click.ClickException(f"cannot write {out}: {exc.strerror or exc}") from exc
    click.echo(f"{out}: {avatar} as a LAM archive ({len(data) / 1e6:.1f} MB) on {Path(source['source']).name}'s topology")
