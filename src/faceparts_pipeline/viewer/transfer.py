"""The viewer's transfer panel behind the buttons: preview with the swap pipeline's code, save with the pipeline.

A preview plans the transfer with :func:`faceparts_pipeline.swap.plan.plan_transfers` and merges it
with :func:`~faceparts_pipeline.swap.plan.edit_avatar`, the functions the swap pipeline's nodes call;
saving runs the swap pipeline itself through a
``KedroSession`` with the same ``swap.*`` runtime parameters that the shown command passes, so a
transfer chosen by eye is written (versioned, with its pictures) exactly as
``kedro run --pipelines=swap --params ...`` writes it.
"""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from kedro.framework.session import KedroSession
from kedro.framework.startup import bootstrap_project

from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.plan import edit_avatar, plan_transfers, source_piece, swap_command_line
from faceparts_pipeline.swap.transfer import STRATEGIES
from faceparts_pipeline.viewer.catalog import AvatarData


@dataclass(frozen=True)
class TransferChoice:
    """What the transfer panel holds: the ``swap.*`` parameters of one transfer."""

    source: str
    target: str
    segments: tuple[str, ...]
    strategy: str = "replacement"
    n: int = 2
    o: float = 0.3
    hair_transplant: bool = False

    def swap_params(self) -> dict[str, Any]:
        """The ``swap`` runtime parameters (what ``--params "swap.source=...,..."`` nests to)."""
        if self.strategy not in STRATEGIES:
            raise ValueError(f"transfer strategy: expected one of {STRATEGIES}, found {self.strategy!r}")
        return {
            "source": self.source,
            "segments": list(self.segments),
            "target": self.target,
            "strategy": self.strategy,
            "n": int(self.n),
            "o": float(self.o),
            "hair_transplant": bool(self.hair_transplant),
        }

    @property
    def name(self) -> str:
        """The transfer's name, as the swap pipeline's outputs are keyed."""
        return plan_transfers(self.swap_params())[0]["name"]

    def _pairs(self) -> dict[str, str]:
        p = self.swap_params()
        pairs = {f"swap.{k}": str(v) for k, v in p.items() if k != "segments"}
        pairs["swap.hair_transplant"] = str(self.hair_transplant).lower()
        return pairs

    def kedro_command(self) -> str:
        """``kedro run --pipelines=swap --params ...`` that writes this transfer (segments joined with '+')."""
        pairs = self._pairs()
        items = [f"swap.source={self.source}", f"swap.segments={'+'.join(self.segments)}", f"swap.target={self.target}"]
        items += [f"{k}={v}" for k, v in pairs.items() if k not in ("swap.source", "swap.target")]
        return shlex.join(["kedro", "run", "--pipelines=swap", "--params", ",".join(items)])

    def project_command(self) -> str:
        """The same as ``faceparts-pipeline swap ...`` (the project's command)."""
        return swap_command_line(self._pairs(), list(self.segments))


@dataclass
class Preview:
    """A transfer merged in memory: the edited avatar, its rig, and which rows came from the source."""

    choice: TransferChoice
    table: pd.DataFrame
    rig: Rig
    transferred: np.ndarray
    summary: dict[str, Any] = field(default_factory=dict)


def preview(choice: TransferChoice, source: AvatarData, target: AvatarData) -> Preview:
    """Merge the chosen segments of ``source`` into ``target`` with the swap pipeline's code, nothing written."""
    if source.segments is None or source.segment_gaussians is None:
        raise ValueError(source.missing_segments_hint())
    if not choice.segments:
        raise ValueError("choose at least one segment of the source to transfer")
    (transfer,) = plan_transfers(choice.swap_params())
    piece = source_piece(transfer, source.segments, source.segment_gaussians, transfer["source"])
    result, rig = edit_avatar(transfer, piece, source.rig, target.table, target.rig)
    chosen = piece["segments"]
    summary = {
        "transferred": len(result.transferred),
        "removed": int(result.changes["removed"].sum()),
        "dimmed": int(result.changes["dimmed"].sum()),
        "segments": chosen,
    }
    return Preview(choice, result.merged, rig, np.asarray(result.transferred), summary)


def save(choice: TransferChoice, project_path: str | Path, env: str | None = None) -> dict[str, Any]:
    """Run the swap pipeline for this transfer in a fresh ``KedroSession`` (as ``faceparts-pipeline swap`` does)."""
    path = Path(project_path)
    bootstrap_project(path)
    # the pipeline registry reads the avatar list of KEDRO_PROJECT_PATH (else the working directory)
    before = os.environ.get("KEDRO_PROJECT_PATH")
    os.environ["KEDRO_PROJECT_PATH"] = str(path)
    try:
        with KedroSession.create(project_path=path, env=env, runtime_params={"swap": choice.swap_params()}) as session:
            return session.run(pipeline_names=["swap"])
    finally:
        if before is None:
            os.environ.pop("KEDRO_PROJECT_PATH", None)
        else:
            os.environ["KEDRO_PROJECT_PATH"] = before
