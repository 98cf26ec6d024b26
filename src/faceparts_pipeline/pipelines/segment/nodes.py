"""Thin nodes over :mod:`faceparts_pipeline.segment`."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.render.framing import cameras_from_params
from faceparts_pipeline.render.pictures import avatar_splats, categorical_colours, contact_sheet, render_grid
from faceparts_pipeline.render.visibility import avatar_shown_share, face_views
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import build_catalog, elongation, gaussian_names
from faceparts_pipeline.segment.checkpoint import relabel, to_checkpoint
from faceparts_pipeline.segment.cluster import NOISE
from faceparts_pipeline.segment.features import FEATURE_NAMES, INPUT_COLUMNS
from faceparts_pipeline.segment.grouping import group_segments, needs_face_views, needs_views
from faceparts_pipeline.segment.scores import segmentation_scores
from faceparts_pipeline.segment.settings import segment_settings
from faceparts_pipeline.segment.train import train_disentangler

log = logging.getLogger(__name__)


def _split(features: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    return features[INPUT_COLUMNS].to_numpy(np.float32), features[FEATURE_NAMES].to_numpy(np.float32)


def train_model(features: pd.DataFrame, params: dict[str, Any]) -> tuple[dict[str, Any], pd.DataFrame]:
    """Train the disentangler; returns its checkpoint and the per-epoch loss curve."""
    avatar = features.attrs.get(gt.ATTR_AVATAR, "")
    settings = segment_settings(params)
    model_config, training = settings.model, settings.training
    xyz, targets = _split(features)
    result = train_disentangler(xyz, targets, model_config, training, desc=f"{avatar} disentangler")
    log.info(
        "%s: trained k=%d for %d of at most %d epochs, final loss %.5f, channel usage %s",
        avatar,
        model_config.k,
        len(result.loss_history),
        training.epochs,
        result.loss_history[-1],
        np.round(result.channel_usage, 3).tolist(),
    )
    history = pd.DataFrame({"epoch": np.arange(len(result.loss_history)), "loss": result.loss_history, "mse": result.mse_history})
    return to_checkpoint(result, training, avatar), history


def label_gaussians(checkpoint: dict[str, Any], features: pd.DataFrame) -> pd.DataFrame:
    """Each Gaussian's bottleneck channel (argmax of the logits, no noise)."""
    xyz, _ = _split(features)
    return pd.DataFrame({"channel": relabel(checkpoint, xyz)})


def _timestep_of(global_gaussians: pd.DataFrame, rig: Rig) -> int:
    """The rig timestep the Gaussians were globalized at (the neutral one when not recorded)."""
    timestep = global_gaussians.attrs.get("timestep")
    return rig.neutral_timestep if timestep is None else int(timestep)


def cluster_segments(
    global_gaussians: pd.DataFrame,
    channels: pd.DataFrame,
    rig: Rig | None,
    gaussians: pd.DataFrame,
    gaussian_regions: pd.DataFrame,
    params: dict[str, Any],
) -> pd.DataFrame:
    """Cluster inside each channel (``segment.dbscan.method``; surface needs the rig and the binding).

    ``cluster`` -1 is a dropped noise point; ``was_noise`` marks every point that was noise before
    ``segment.dbscan.noise`` attached or kept it. ``channel`` is the channel a Gaussian's segment is
    filed under: its own bottleneck channel, except on a mesh piece kept whole (``whole_pieces``: an
    eyeball), filed under the piece's majority channel. The network's own labels stay in ``channels``.
    """
    binding = gaussians[gt.BINDING].to_numpy() if gt.BINDING in gaussians.columns else None
    settings = segment_settings(params)
    grouped = group_segments(
        global_gaussians[gt.POSITION].to_numpy(np.float64),
        channels["channel"].to_numpy(),
        settings,
        regions=_regions_of(gaussian_regions, gaussians) if settings.split.enabled else None,
        binding=binding,
        faces=None if rig is None else rig.faces,
        vertices=None if rig is None else rig.vertices_at(_timestep_of(global_gaussians, rig)),
        colours=gt.rgb_from_dc(gaussians[gt.F_DC].to_numpy()),
        opacity=gt.opacity_of(gaussians),
        shown=avatar_shown_share(gaussians, rig) if needs_views(settings) else None,
        elongation=elongation(gaussians),
        coverage_votes=face_views(gaussians, rig).coverage_votes if needs_face_views(settings) else None,
    )
    out = pd.DataFrame({"channel": grouped.channel, "cluster": grouped.cluster, "was_noise": grouped.was_noise})
    out["eps"] = out["channel"].map(grouped.eps).astype("float64")
    if grouped.part is not None:  # what each segment was made as; with grown hair, only those are hair parts
        out["part"] = pd.Series(grouped.part, dtype="string").fillna("")
        out["grown"] = grouped.grown
    return out


def _regions_of(gaussian_regions: pd.DataFrame, gaussians: pd.DataFrame) -> np.ndarray:
    """The region of every Gaussian, checked against the avatar's Gaussian count."""
    if len(gaussian_regions) != len(gaussians):
        raise ValueError(f"gaussian_regions has {len(gaussian_regions)} rows for {len(gaussians)} Gaussians: rerun find_regions")
    return gaussian_regions["region"].astype(object).to_numpy()


def catalog_segments(
    gaussians: pd.DataFrame,
    global_gaussians: pd.DataFrame,
    clusters: pd.DataFrame,
    gaussian_regions: pd.DataFrame,
    params: dict[str, Any],
) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, pd.DataFrame]]:
    """Segment table, the segments' local Gaussians, and one global 3DGS PLY table per segment."""
    semantic = segment_settings(params).semantic
    segments, members = build_catalog(
        gaussians,
        global_gaussians,
        clusters["channel"].to_numpy(),
        clusters["cluster"].to_numpy(),
        _regions_of(gaussian_regions, gaussians),
        semantic.regions,
        list(semantic.strand_parts),
        semantic.min_elongation,
        made_as=clusters["part"].astype(str).to_numpy() if "part" in clusters.columns else None,
        hair_only_grown=bool(clusters["grown"].any()) if "grown" in clusters.columns else False,
    )
    keep = clusters["cluster"].to_numpy() != NOISE
    world = global_gaussians[keep].drop(columns=[gt.BINDING], errors="ignore").reset_index(drop=True)
    world.attrs = {**global_gaussians.attrs, gt.ATTR_FRAME: "global"}
    plys = {}
    for row in segments.itertuples():
        part = world[(members["segment_id"] == row.segment_id).to_numpy()].reset_index(drop=True)
        part.attrs = dict(world.attrs)
        plys[f"{row.segment_id}_{row.name}"] = part
    avatar = gaussians.attrs.get(gt.ATTR_AVATAR, "")
    log.info("%s: %d segments: %s", avatar, len(segments), dict(segments.groupby("name")["count"].sum()))
    return segments, members, plys


def score_segmentation(clusters: pd.DataFrame, segments: pd.DataFrame, ground_truth: pd.DataFrame) -> dict[str, Any]:
    """ARI of channels and segments against the true parts, best-match IoU per part, and per part the IoU of the
    segments named like it (what a swap takes) with the hair parts named where the truth has none."""
    if len(clusters) != len(ground_truth):
        raise ValueError(f"ground truth has {len(ground_truth)} rows for {len(clusters)} Gaussians")
    channels, cluster = clusters["channel"].to_numpy(), clusters["cluster"].to_numpy()
    scores = segmentation_scores(
        channels, cluster, ground_truth["part"].astype(str).to_numpy(), gaussian_names(channels, cluster, segments)
    )
    log.info(
        "ari_channels %.3f ari_segments %.3f best_iou %s named_iou %s named_without_truth %s",
        scores["ari_channels"],
        scores["ari_segments"],
        {k: round(v, 3) for k, v in scores["best_iou"].items()},
        {k: round(v, 3) for k, v in scores["named_iou"].items()},
        scores["named_without_truth"],
    )
    return scores


def _was_noise(clusters: pd.DataFrame) -> np.ndarray:
    """Points that were noise before attachment (older clusters tables have no ``was_noise``: dropped points)."""
    if "was_noise" in clusters.columns:
        return clusters["was_noise"].to_numpy(bool)
    return (clusters["cluster"] == NOISE).to_numpy()


def segment_metrics(
    history: pd.DataFrame,
    clusters: pd.DataFrame,
    segments: pd.DataFrame,
    region_scores: dict[str, float],
    scores: dict[str, Any] | None = None,
) -> dict:
    """What MLflow tracks per avatar: the loss curve, channel usage, segment count, noise, scores."""
    metrics: dict[str, Any] = {
        "loss": [{"value": float(v), "step": int(s)} for s, v in zip(history["epoch"], history["loss"], strict=True)],
        "num_segments": {"value": float(len(segments)), "step": 0},
        "noise_fraction": {"value": float(_was_noise(clusters).mean()), "step": 0},
    }
    usage = clusters["channel"].value_counts(normalize=True)
    for channel, share in usage.items():
        metrics[f"channel_usage_{int(channel)}"] = {"value": float(share), "step": 0}
    for channel, eps in clusters.groupby("channel")["eps"].first().dropna().items():
        metrics[f"eps_channel_{int(channel)}"] = {"value": float(eps), "step": 0}
    for region, iou in region_scores.items():  # landmark regions against the rig's own
        metrics[f"region_iou_{region}"] = {"value": float(iou), "step": 0}
    if scores:
        metrics["ari_channels"] = {"value": scores["ari_channels"], "step": 0}
        metrics["ari_segments"] = {"value": scores["ari_segments"], "step": 0}
        for part, iou in scores["best_iou"].items():
            metrics[f"best_iou_{part}"] = {"value": float(iou), "step": 0}
        for part, iou in scores.get("named_iou", {}).items():
            metrics[f"named_iou_{part}"] = {"value": float(iou), "step": 0}
        for part, count in scores.get("named_without_truth", {}).items():
            metrics[f"named_without_truth_{part}"] = {"value": float(count), "step": 0}
    return metrics


SKIN_COLOUR = (0.93, 0.82, 0.72)  # every skin segment: the parts stand out against one skin tone


def segment_colours(segments: pd.DataFrame, max_legend: int = 24) -> tuple[dict[str, tuple], dict[str, tuple]]:
    """A colour per segment and the legend: named parts first, each its own colour (so no two parts share
    one), every ``skin`` segment one skin tone (one legend entry), then the unnamed segments."""
    named = segments[segments["name"] != "skin"]
    parts = pd.concat([named[named["name"] != "segment"], named[named["name"] == "segment"]])
    palette = categorical_colours(len(parts))
    colour_of = {row.segment_id: palette[i] for i, row in enumerate(parts.itertuples())}
    legend = {f"{row.segment_id} {row.name}": colour_of[row.segment_id] for row in parts.itertuples()}
    legend = dict(list(legend.items())[:max_legend])
    skin = segments.loc[segments["name"] == "skin", "segment_id"]
    colour_of.update({segment_id: SKIN_COLOUR for segment_id in skin})
    if len(skin):
        legend[f"skin ({len(skin)} segments)"] = SKIN_COLOUR
    return colour_of, legend


def draw_segments(
    gaussians: pd.DataFrame, rig: Rig | None, clusters: pd.DataFrame, segments: pd.DataFrame, params: dict[str, Any]
) -> PILImage.Image:
    """Contact sheet: the avatar, its Gaussians by bottleneck channel, and by segment (noise grey)."""
    avatar = gaussians.attrs.get(gt.ATTR_AVATAR, "")
    cameras = cameras_from_params(rig, None if rig is not None else globalize(gaussians, None, 0), params)
    channel = clusters["channel"].to_numpy()
    palette = categorical_colours(max(int(channel.max()) + 1, 1) + len(segments))
    channel_rgb = np.array(palette, dtype=np.float32)[channel]
    keys = np.array([f"c{c}_s{k}" for c, k in zip(channel, clusters["cluster"], strict=True)])
    segment_rgb = np.full((len(keys), 3), 0.75, dtype=np.float32)
    colour_of, legend = segment_colours(segments)
    for segment_id, colour in colour_of.items():
        segment_rgb[keys == segment_id] = colour
    t = 0 if rig is None else rig.neutral_timestep
    rows = [
        render_grid(lambda _: avatar_splats(gaussians, rig, t), [t], list(cameras.values()), desc=f"{avatar} look")[0],
        render_grid(
            lambda _: avatar_splats(gaussians, rig, t, channel_rgb), [t], list(cameras.values()), desc=f"{avatar} channels"
        )[0],
        render_grid(
            lambda _: avatar_splats(gaussians, rig, t, segment_rgb), [t], list(cameras.values()), desc=f"{avatar} segments"
        )[0],
    ]
    return contact_sheet(
        rows, ["avatar", "channels", "segments"], list(cameras), f"{avatar}: bottleneck channels and segments", legend
    )
