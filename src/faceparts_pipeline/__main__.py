"""``faceparts-pipeline`` / ``python -m faceparts_pipeline``: ``[run] [OPTIONS]`` runs the project like ``kedro run``;
``swap ...`` runs one transfer (:mod:`faceparts_pipeline.cli`)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from kedro.framework.cli.utils import find_run_command
from kedro.framework.project import configure_project


def main(args: Sequence[str] | None = None, **kwargs) -> object:
    """Dispatch to a project command by name (``run``, ``swap``, ``--help``), else to ``run`` as Kedro's template does."""
    package_name = Path(__file__).parent.name
    configure_project(package_name)
    interactive = hasattr(sys, "ps1")
    kwargs.setdefault("standalone_mode", not interactive)
    kwargs.setdefault("prog_name", "faceparts-pipeline")
    argv = sys.argv[1:] if args is None else list(args)
    from faceparts_pipeline.cli import cli  # noqa: PLC0415  (after configure_project)

    if argv and (argv[0] in cli.commands or argv[0] in ("--help", "-h")):
        return cli.main(argv, **kwargs)
    run = find_run_command(package_name)
    return run.main(argv, **kwargs)


if __name__ == "__main__":
    main()
