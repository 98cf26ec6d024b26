"""Parameters the pipeline *structure* depends on (which avatars get a namespace).

Kedro builds pipelines before it loads parameters, so the avatar list is read here from the
project's ``conf/`` with Kedro's own config loader.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from kedro.config import OmegaConfigLoader


def load_parameters(project_path: Path | None = None) -> dict[str, Any]:
    """The merged ``parameters*`` config of the project at ``project_path`` (default: cwd)."""
    project_path = Path(project_path or os.environ.get("KEDRO_PROJECT_PATH") or Path.cwd())
    loader = OmegaConfigLoader(conf_source=str(project_path / "conf"), base_env="base", default_run_env="local")
    return dict(loader["parameters"])


def demo_avatar_ids(params: dict[str, Any]) -> list[str]:
    """Ids of the demo avatars ``synthesize`` writes: ``<prefix><index:02d>``."""
    synth = params.get("synthesize") or {}
    count, prefix = int(synth.get("count", 0)), str(synth.get("prefix", "demo_"))
    return [f"{prefix}{i:02d}" for i in range(count)]


def configured_avatar_ids(params: dict[str, Any]) -> list[str]:
    """The avatars the analysis pipelines run on: ``avatars`` or, if null, the demo avatars."""
    avatars = params.get("avatars")
    if avatars is None:
        return demo_avatar_ids(params)
    if not isinstance(avatars, list) or not all(isinstance(a, str) and a for a in avatars):
        raise ValueError(f"conf parameters 'avatars': expected a list of avatar ids (folder names), found {avatars!r}")
    return list(avatars)
