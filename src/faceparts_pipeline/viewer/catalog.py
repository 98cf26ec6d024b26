"""The viewer's window on the project: avatars, segments and swap outputs, loaded through its Kedro catalog.

Everything the viewer shows is read with the same dataset entries the pipelines write, so the page
shows exactly what ``kedro run`` produced (the newest version of each versioned dataset).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project
from kedro.io import DatasetError

from faceparts_pipeline.project_config import configured_avatar_ids
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)
SWAP_PREFIX = "swap_"  # an edited avatar's catalog namespace: swap_<source>__<segments>__<target>
FIRST_RUN = "make demo"  # what a fresh clone runs to have avatars and segments


class ViewerError(ValueError):
    """Something the viewer cannot show, with what to do about it."""


@dataclass
class AvatarData:
    """One avatar as the catalog holds it; ``segments`` and ``clusters`` are None before the segment pipeline ran."""

    avatar_id: str
    table: pd.DataFrame  # triangle-local Gaussians (global for a plain capture)
    rig: Rig | None
    segments: pd.DataFrame | None = None
    segment_gaussians: pd.DataFrame | None = None
    clusters: pd.DataFrame | None = None
    regions: pd.DataFrame | None = None  # one region per rig face
    gaussian_regions: pd.DataFrame | None = None  # one region per Gaussian (landmark regions overlay)

    @property
    def is_swap(self) -> bool:
        return self.avatar_id.startswith(SWAP_PREFIX)

    def missing_segments_hint(self) -> str:
        """What to run before this avatar has segments."""
        if self.is_swap:
            return (
                f"`{self.avatar_id}` is a swap output: it has no segments of its own until you add it to `avatars` "
                "in conf/local/parameters.yml and run `kedro run --pipelines=segment`"
            )
        return (
            f"no segments for `{self.avatar_id}` yet: run `{FIRST_RUN}` (everything) or "
            f"`kedro run --pipelines=segment --namespaces={self.avatar_id}`, then reload this page"
        )


class ProjectCatalog:
    """The catalog and parameters of the Kedro project at ``project_path`` (``env`` as ``kedro run --env``)."""

    def __init__(self, project_path: str | Path, env: str | None = None) -> None:
        self.project_path = Path(project_path).resolve()
        if not (self.project_path / "pyproject.toml").exists():
            raise ViewerError(f"no Kedro project at {self.project_path}: start the viewer inside the project folder")
        self.env = env
        bootstrap_project(self.project_path)
        self.reload()

    def reload(self) -> None:
        """Read conf/ again (new swap outputs and segment versions are found on every load anyway)."""
        with KedroSession.create(project_path=self.project_path, env=self.env) as session:
            context = session.load_context()
            self.catalog = context.catalog
            self.params: dict[str, Any] = dict(context.params)

    def configured_avatars(self) -> list[str]:
        """The project's avatars (parameter ``avatars``, else the demo avatars)."""
        return configured_avatar_ids(self.params)

    def avatars_on_disk(self) -> list[str]:
        """The configured avatars whose point cloud exists."""
        return [a for a in self.configured_avatars() if self.catalog.exists(f"{a}.point_cloud")]

    def swap_outputs(self) -> list[str]:
        """Every saved transfer, as its catalog namespace ``swap_<transfer>`` (sorted)."""
        avatars = self.configured_avatars()
        if not avatars:
            return []
        try:  # every target's "<target>.swap_point_clouds" partitions one shared folder: any of them lists all
            partitions = self.catalog.load(f"{avatars[0]}.swap_point_clouds")
        except DatasetError:  # no partition yet: the swap pipeline has not run
            return []
        return sorted({f"{SWAP_PREFIX}{key.split('/')[0]}" for key in partitions})

    def known_avatars(self) -> list[str]:
        """What the avatar picker offers: avatars on disk, then swap outputs."""
        return self.avatars_on_disk() + self.swap_outputs()

    def check_avatar(self, avatar_id: str) -> None:
        """Raise :class:`ViewerError` naming the known avatars when ``avatar_id`` is none of them."""
        known = self.known_avatars()
        if avatar_id not in known:
            configured = self.configured_avatars()
            why = (
                f"it is configured but data/01_raw/avatars/{avatar_id}/ has no avatar (run `{FIRST_RUN}`)"
                if avatar_id in configured
                else "it is neither a configured avatar (parameter `avatars`) nor a saved swap"
            )
            raise ViewerError(f"unknown avatar '{avatar_id}': {why}; known: {known or 'none'}")

    def _optional(self, name: str) -> Any:
        try:
            return self.catalog.load(name) if self.catalog.exists(name) else None
        except DatasetError as exc:
            log.warning("viewer: could not load %s (%s)", name, exc)
            return None

    def load_avatar(self, avatar_id: str) -> AvatarData:
        """An avatar, its rig and, where the segment pipeline has written them, its segments and regions."""
        self.check_avatar(avatar_id)
        data = AvatarData(avatar_id, self.catalog.load(f"{avatar_id}.point_cloud"), self.catalog.load(f"{avatar_id}.rig"))
        for name in ("segments", "segment_gaussians", "clusters", "regions", "gaussian_regions"):
            setattr(data, name, self._optional(f"{avatar_id}.{name}"))
        if data.clusters is not None and len(data.clusters) != len(data.table):
            log.warning("viewer: %s.clusters does not match its point cloud (stale): segments not shown", avatar_id)
            data.segments = data.clusters = None
        return data
