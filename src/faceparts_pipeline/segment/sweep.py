"""The sweep's work for one avatar: one model per k, then every clustering cell on its channels, one row each.

Kedro-free; the sweep pipeline's ``sweep_cells`` node calls :func:`prepare_sweep` once and
:func:`sweep_k` per k. A cell clusters exactly as the segment pipeline would with its settings
(:func:`faceparts_pipeline.segment.grouping.group_segments` serves both).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.render.visibility import AvatarViews, avatar_shown_share, face_views
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import elongation
from faceparts_pipeline.segment.features import FEATURE_NAMES, INPUT_COLUMNS
from faceparts_pipeline.segment.grouping import Grouping, group_segments, needs_face_views, needs_views
from faceparts_pipeline.segment.inputs import regions_of_gaussians
from faceparts_pipeline.segment.model import DisentanglerConfig, PointInputs
from faceparts_pipeline.segment.scores import segment_ids, segmentation_scores
from faceparts_pipeline.segment.sweep_grid import ClusteringCell
from faceparts_pipeline.segment.train import TrainingConfig, TrainingResult, train_disentangler

if TYPE_CHECKING:  # the regions package loads MediaPipe; only a split variant needs it
    from faceparts_pipeline.regions.settings import RegionSettings


@dataclass(frozen=True)
class SweepAvatar:
    """What every cell of one avatar's sweep trains and clusters with, computed once."""

    avatar: str
    xyz: np.ndarray
    targets: np.ndarray
    world: np.ndarray
    region_of: np.ndarray | None
    binding: np.ndarray | None
    faces: np.ndarray | None
    vertices: np.ndarray | None
    colours: np.ndarray
    opacity: np.ndarray
    elongation: np.ndarray
    shown: np.ndarray | None
    face: AvatarViews | None
    truth: np.ndarray | None


def prepare_sweep(
    features: pd.DataFrame,
    global_gaussians: pd.DataFrame,
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    cells: list[ClusteringCell],
    regions: RegionSettings,
    ground_truth: pd.DataFrame | None,
) -> SweepAvatar:
    """The avatar's inputs, regions (only if a cell splits by region) and views (only if a cell's rules look)."""
    avatar = features.attrs.get(gt.ATTR_AVATAR, "") or global_gaussians.attrs.get(gt.ATTR_AVATAR, "")
    timestep = global_gaussians.attrs.get("timestep")
    return SweepAvatar(
        avatar=avatar,
        xyz=features[INPUT_COLUMNS].to_numpy(np.float32),
        targets=features[FEATURE_NAMES].to_numpy(np.float32),
        world=global_gaussians[gt.POSITION].to_numpy(np.float64),
        region_of=regions_of_gaussians(point_cloud, rig, regions) if any(c.split for c in cells) else None,
        binding=global_gaussians[gt.BINDING].to_numpy() if gt.BINDING in global_gaussians.columns else None,
        faces=None if rig is None else rig.faces,
        vertices=None if rig is None else rig.vertices_at(rig.neutral_timestep if timestep is None else int(timestep)),
        colours=gt.rgb_from_dc(point_cloud[gt.F_DC].to_numpy()),
        opacity=gt.opacity_of(point_cloud),
        elongation=elongation(point_cloud),
        # the views the hair rule looks from, once per avatar
        shown=avatar_shown_share(point_cloud, rig) if any(needs_views(c.segment) for c in cells) else None,
        face=face_views(point_cloud, rig) if any(needs_face_views(c.segment) for c in cells) else None,
        truth=ground_truth["part"].astype(str).to_numpy() if ground_truth is not None else None,
    )


def cluster_cell(prepared: SweepAvatar, channels: np.ndarray, cell: ClusteringCell) -> Grouping:
    """The cell's clustering of one model's channels, as the segment pipeline would cluster with its settings."""
    return group_segments(
        prepared.world,
        channels,
        cell.segment,
        prepared.region_of,
        binding=prepared.binding,
        faces=prepared.faces,
        vertices=prepared.vertices,
        colours=prepared.colours,
        opacity=prepared.opacity,
        shown=prepared.shown,
        elongation=prepared.elongation,
        coverage_votes=None if prepared.face is None else prepared.face.coverage_votes,
    )


def cell_row(
    prepared: SweepAvatar, k: int, cell: ClusteringCell, grouped: Grouping, result: TrainingResult, epochs: int
) -> dict[str, Any]:
    """One cell's flat parameters and metrics (an MLflow child run), with the ground-truth scores where there is truth."""
    segments = segment_ids(grouped.channel, grouped.cluster)
    row = {
        "avatar": prepared.avatar,
        "k": k,
        "variant": cell.variant,
        "eps": cell.eps,
        "min_samples": cell.min_samples,
        "method": grouped.method,
        "noise": grouped.noise,
        "split": cell.split,
        "epochs": epochs,
        "final_loss": result.loss_history[-1],
        "channels_used": int((result.channel_usage > 0).sum()),
        "num_segments": int(len(np.unique(segments[segments >= 0]))),
        "noise_fraction": float(grouped.was_noise.mean()),  # before attachment
        "dropped_fraction": float((grouped.cluster < 0).mean()),  # Gaussians in no segment
        **{f"channel_usage_{c}": float(u) for c, u in enumerate(result.channel_usage)},
    }
    if prepared.truth is not None:
        scores = segmentation_scores(grouped.channel, grouped.cluster, prepared.truth)
        row.update({"ari_channels": scores["ari_channels"], "ari_segments": scores["ari_segments"]})
        row.update({f"best_iou_{p}": v for p, v in scores["best_iou"].items()})
        row["mean_best_iou"] = float(np.mean(list(scores["best_iou"].values())))
    return row


def sweep_k(
    prepared: SweepAvatar, k: int, cells: list[ClusteringCell], model: DisentanglerConfig, training: TrainingConfig
) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """Train the model with bottleneck size ``k``, cluster with every cell: its rows, and the first cell's labels."""
    model_config = replace(model, k=int(k))
    result = train_disentangler(prepared.xyz, prepared.targets, model_config, training, desc=f"{prepared.avatar} k={k}")
    channels = result.model.label(PointInputs.build(prepared.xyz, model_config))
    rows, labels = [], {}
    for j, cell in enumerate(cells):
        grouped = cluster_cell(prepared, channels, cell)
        rows.append(cell_row(prepared, int(k), cell, grouped, result, training.epochs))
        if j == 0:
            labels[f"channel_k{k}"] = channels.astype(np.int64)
            labels[f"segment_k{k}"] = segment_ids(grouped.channel, grouped.cluster)
    return rows, labels
