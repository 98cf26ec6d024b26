"""The ``segment`` parameters (``parameters_segment.yml``) as one frozen dataclass, parsed once by the nodes."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.segment.cluster import ClusteringSettings
from faceparts_pipeline.segment.model import DisentanglerConfig
from faceparts_pipeline.segment.region_split import SemanticSettings, SplitSettings
from faceparts_pipeline.segment.train import PARAMS_FILE, TrainingConfig


@dataclass(frozen=True)
class SegmentSettings:
    """Everything the segment pipeline (and the sweep's cells) train and group with."""

    timestep: int | None = setting(None, ge=0)  # rig timestep to globalize at; None: the rig's neutral one
    model: DisentanglerConfig = setting(DisentanglerConfig())
    training: TrainingConfig = setting(TrainingConfig())
    dbscan: ClusteringSettings = setting(ClusteringSettings())  # group clustering inside each channel
    split: SplitSettings = setting(SplitSettings())
    semantic: SemanticSettings = setting(SemanticSettings())


def segment_settings(params: Mapping[str, Any] | SegmentSettings | None) -> SegmentSettings:
    """The ``segment`` block as :class:`SegmentSettings` (settings already parsed pass through)."""
    if isinstance(params, SegmentSettings):
        return params
    return from_mapping(SegmentSettings, params, PARAMS_FILE, "segment")
