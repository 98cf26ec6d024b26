"""Parameters the pipeline *structure* depends on (which avatars get a namespace).

Kedro builds pipelines before it loads parameters, so the avatar list is read here from the
project's ``conf/`` with Kedro's own config loader.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import fsspec
from kedro.config import OmegaConfigLoader
from kedro.utils import find_kedro_project
from omegaconf.resolvers import oc

from faceparts_pipeline.parameters import from_mapping, setting


def project_path() -> Path:
    """The Kedro project being run: ``KEDRO_PROJECT_PATH``, else the project holding the working directory.

    Searching upwards (as Kedro's CLI and IPython extension do) lets a notebook kernel, whose working
    directory is ``notebooks/``, build the pipelines of the project it belongs to.
    """
    if os.environ.get("KEDRO_PROJECT_PATH"):
        return Path(os.environ["KEDRO_PROJECT_PATH"])
    return find_kedro_project(Path.cwd()) or Path.cwd()


def run_env() -> str:
    """The configuration environment pipelines are built for: ``KEDRO_ENV`` (which Kedro's session reads too) or ``local``."""
    return os.environ.get("KEDRO_ENV") or "local"


def load_parameters(path: Path | None = None, env: str | None = None) -> dict[str, Any]:
    """The merged ``parameters*`` config of the project at ``path`` (default: :func:`project_path`) in ``env``."""
    return dict(_loader(path, env)["parameters"])


def _loader(path: Path | None, env: str | None) -> OmegaConfigLoader:
    path = Path(path or project_path())
    return OmegaConfigLoader(
        conf_source=str(path / "conf"),
        base_env="base",
        default_run_env="local",
        env=env or run_env(),
        custom_resolvers={"oc.env": oc.env},
    )


def data_root(path: Path | None = None, env: str | None = None) -> str:
    """The data root the catalog's paths start at (``data_root`` in globals; a relative one is under the project)."""
    root = str(_loader(path, env)["globals"].get("data_root") or "data")
    if "://" in root or Path(root).is_absolute():
        return root
    return str(Path(path or project_path()) / root)


def data_exists(root: str, relative: str) -> bool:
    """Whether ``root/relative`` exists, on a local folder or any fsspec URL."""
    fs, base = fsspec.core.url_to_fs(root)
    return bool(fs.exists(f"{base.rstrip('/')}/{relative}"))


@dataclass(frozen=True)
class DemoIds:
    """The part of the ``synthesize`` block the pipelines' structure depends on: how many demo avatars, named how
    (the rest of the block is :class:`~faceparts_pipeline.demo.avatars.DemoSettings`)."""

    count: int = setting(6, ge=0)
    prefix: str = setting("demo_")


def demo_ids_settings(synthesize: Mapping[str, Any] | None) -> DemoIds:
    """``count`` and ``prefix`` of the ``synthesize`` block, checked."""
    given = {k: v for k, v in (synthesize or {}).items() if k in DemoIds.__dataclass_fields__}
    return from_mapping(DemoIds, given, "parameters_synthesize.yml", "synthesize")


def demo_avatar_ids(params: dict[str, Any]) -> list[str]:
    """Ids of the demo avatars ``synthesize`` writes: ``<prefix><index:02d>`` (none without a ``synthesize`` block)."""
    if params.get("synthesize") is None:
        return []
    ids = demo_ids_settings(params["synthesize"])
    return [f"{ids.prefix}{i:02d}" for i in range(ids.count)]


def configured_avatar_ids(params: dict[str, Any]) -> list[str]:
    """The avatars the analysis pipelines run on: ``avatars`` or, if null, the demo avatars."""
    avatars = params.get("avatars")
    if avatars is None:
        return demo_avatar_ids(params)
    if not isinstance(avatars, list) or not all(isinstance(a, str) and a for a in avatars):
        raise ValueError(f"conf parameters 'avatars': expected a list of avatar ids (folder names), found {avatars!r}")
    return list(avatars)
