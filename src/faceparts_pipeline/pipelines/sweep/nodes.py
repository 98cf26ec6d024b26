"""Thin nodes of the sweep: one model per k, clustering re-run for every variant / eps / min_samples, then a summary.

Each row of a sweep table is one (avatar, k, variant, eps, min_samples) cell; :class:`faceparts_pipeline.hooks.SweepRunsHook`
turns the rows into MLflow child runs of the sweep's run.
"""

from __future__ import annotations

import io
import logging
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from PIL import Image as PILImage  # noqa: E402

from faceparts_pipeline import gaussian_table as gt  # noqa: E402
from faceparts_pipeline.render.framing import cameras_from_params  # noqa: E402
from faceparts_pipeline.render.pictures import avatar_splats, categorical_colours, contact_sheet, render_grid  # noqa: E402
from faceparts_pipeline.render.visibility import avatar_shown_share, face_views  # noqa: E402
from faceparts_pipeline.rig import Rig  # noqa: E402
from faceparts_pipeline.segment.catalog import elongation  # noqa: E402
from faceparts_pipeline.segment.features import FEATURE_NAMES, INPUT_COLUMNS  # noqa: E402
from faceparts_pipeline.segment.grouping import group_segments, needs_face_views, needs_views  # noqa: E402
from faceparts_pipeline.segment.inputs import regions_of_gaussians  # noqa: E402
from faceparts_pipeline.segment.model import DisentanglerConfig, PointInputs  # noqa: E402
from faceparts_pipeline.segment.scores import segment_ids, segmentation_scores  # noqa: E402
from faceparts_pipeline.segment.sweep_grid import clustering_cells  # noqa: E402
from faceparts_pipeline.segment.train import TrainingConfig, train_disentangler  # noqa: E402

log = logging.getLogger(__name__)


def sweep_cells(
    features: pd.DataFrame,
    global_gaussians: pd.DataFrame,
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    segment: dict[str, Any],
    sweep: dict[str, Any],
    regions: dict[str, Any] | None = None,
    ground_truth: pd.DataFrame | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Train once per k, then cluster with every cell of :func:`clustering_cells`: one row of parameters and
    metrics per (k, variant, eps, min_samples). Variants with the region split find the avatar's regions once.

    Also returns every Gaussian's channel and segment for each k (segments of the first cell), for pictures.
    """
    avatar = features.attrs.get(gt.ATTR_AVATAR, "") or global_gaussians.attrs.get(gt.ATTR_AVATAR, "")
    xyz = features[INPUT_COLUMNS].to_numpy(np.float32)
    targets = features[FEATURE_NAMES].to_numpy(np.float32)
    world = global_gaussians[gt.POSITION].to_numpy(np.float64)
    cells = clustering_cells(segment, sweep)
    region_of = regions_of_gaussians(point_cloud, rig, regions) if any(c.split for c in cells) else None
    binding = global_gaussians[gt.BINDING].to_numpy() if gt.BINDING in global_gaussians.columns else None
    faces = None if rig is None else rig.faces
    timestep = global_gaussians.attrs.get("timestep")
    vertices = None if rig is None else rig.vertices_at(rig.neutral_timestep if timestep is None else int(timestep))
    training = TrainingConfig(**{**segment["training"], **sweep.get("training", {})})
    truth = ground_truth["part"].astype(str).to_numpy() if ground_truth is not None else None
    colours = gt.rgb_from_dc(point_cloud[gt.F_DC].to_numpy())
    opacity = gt.opacity_of(point_cloud)
    splat_elongation = elongation(point_cloud)
    # the views the hair rule looks from, once per avatar
    shown = avatar_shown_share(point_cloud, rig) if any(needs_views(c.segment) for c in cells) else None
    face = face_views(point_cloud, rig) if any(needs_face_views(c.segment) for c in cells) else None
    rows, labels = [], {}
    for k in sweep["k"]:
        model_config = DisentanglerConfig.from_dict({**segment["model"], "k": int(k)})
        result = train_disentangler(xyz, targets, model_config, training, desc=f"{avatar} k={k}")
        channels = result.model.label(PointInputs.build(xyz, model_config))
        for j, cell in enumerate(cells):
            grouped = group_segments(
                world,
                channels,
                cell.segment,
                region_of,
                binding=binding,
                faces=faces,
                vertices=vertices,
                colours=colours,
                opacity=opacity,
                shown=shown,
                elongation=splat_elongation,
                coverage_votes=None if face is None else face.coverage_votes,
            )
            segments = segment_ids(grouped.channel, grouped.cluster)
            row = {
                "avatar": avatar,
                "k": int(k),
                "variant": cell.variant,
                "eps": cell.eps,
                "min_samples": cell.min_samples,
                "method": grouped.method,
                "noise": grouped.noise,
                "split": cell.split,
                "epochs": training.epochs,
                "final_loss": result.loss_history[-1],
                "channels_used": int((result.channel_usage > 0).sum()),
                "num_segments": int(len(np.unique(segments[segments >= 0]))),
                "noise_fraction": float(grouped.was_noise.mean()),  # before attachment
                "dropped_fraction": float((grouped.cluster < 0).mean()),  # Gaussians in no segment
                **{f"channel_usage_{c}": float(u) for c, u in enumerate(result.channel_usage)},
            }
            if truth is not None:
                scores = segmentation_scores(grouped.channel, grouped.cluster, truth)
                row.update({"ari_channels": scores["ari_channels"], "ari_segments": scores["ari_segments"]})
                row.update({f"best_iou_{p}": v for p, v in scores["best_iou"].items()})
                row["mean_best_iou"] = float(np.mean(list(scores["best_iou"].values())))
            rows.append(row)
            if j == 0:
                labels[f"channel_k{k}"] = channels.astype(np.int64)
                labels[f"segment_k{k}"] = segments
        log.info("%s k=%d: %s", avatar, k, [(r["variant"], r["eps"], r["num_segments"]) for r in rows if r["k"] == k])
    return pd.DataFrame(rows), pd.DataFrame(labels)


def summarize_sweep(*tables: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """All avatars' cells in one table (for the catalog, and a copy for MLflow)."""
    summary = pd.concat(tables, ignore_index=True)
    return summary, summary


def _figure_to_image(fig) -> PILImage.Image:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    buffer.seek(0)
    return PILImage.open(buffer).convert("RGB")


def _first_cells(summary: pd.DataFrame) -> pd.DataFrame:
    """The rows of the sweep's first clustering cell (first variant, eps and min_samples), one per avatar and k."""
    first = summary.iloc[0]
    keys = [c for c in ("variant", "eps", "min_samples") if c in summary]
    return summary[np.logical_and.reduce([summary[c] == first[c] for c in keys])]


def _score_metric(summary: pd.DataFrame) -> str:
    return next(m for m in ("mean_best_iou", "ari_segments", "num_segments") if m in summary)


def plot_sweep(summary: pd.DataFrame) -> tuple[PILImage.Image, PILImage.Image, PILImage.Image]:
    """Metrics against k (first cell), against eps (first variant, every k), and the best score of each variant."""
    metrics = [m for m in ("ari_segments", "mean_best_iou", "num_segments", "noise_fraction") if m in summary]
    by_k, axes_k = plt.subplots(1, len(metrics), figsize=(4 * len(metrics), 3.2))
    by_eps, axes_e = plt.subplots(1, len(metrics), figsize=(4 * len(metrics), 3.2))
    first = _first_cells(summary)
    first_variant = summary[summary["variant"] == summary["variant"].iloc[0]] if "variant" in summary else summary
    for ax_k, ax_e, metric in zip(np.atleast_1d(axes_k), np.atleast_1d(axes_e), metrics, strict=True):
        for avatar, rows in first.groupby("avatar"):
            sel = rows.sort_values("k")
            ax_k.plot(sel["k"], sel[metric], marker="o", label=avatar)
        for (avatar, k), cell in first_variant.groupby(["avatar", "k"]):
            ax_e.plot(cell["eps"], cell[metric], marker="o", label=f"{avatar} k={k}")
        ax_k.set(xlabel="bottleneck size k", title=f"{metric} (eps={first['eps'].iloc[0]})")
        ax_e.set(xlabel="eps", title=metric)
    np.atleast_1d(axes_k)[0].legend(fontsize=7)
    np.atleast_1d(axes_e)[0].legend(fontsize=6)
    return _figure_to_image(by_k), _figure_to_image(by_eps), _plot_variants(summary)


def _plot_variants(summary: pd.DataFrame) -> PILImage.Image:
    """Grouped bars: the best score each clustering variant reaches on each avatar (over k, eps, min_samples)."""
    metric = _score_metric(summary)
    variants = list(dict.fromkeys(summary["variant"])) if "variant" in summary else ["segment"]
    avatars = list(dict.fromkeys(summary["avatar"]))
    fig, ax = plt.subplots(figsize=(1.6 + 1.3 * len(variants), 3.4))
    width = 0.8 / max(len(avatars), 1)
    for a, avatar in enumerate(avatars):
        rows = summary[summary["avatar"] == avatar]
        best = [rows[rows["variant"] == v][metric].max() if "variant" in rows else rows[metric].max() for v in variants]
        ax.bar(np.arange(len(variants)) + (a - (len(avatars) - 1) / 2) * width, best, width, label=avatar)
    ax.set_xticks(np.arange(len(variants)), variants, rotation=20)
    ax.set(ylabel=f"best {metric}", title=f"clustering variants: best {metric} over k, eps, min_samples")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))  # beside the bars, never over them
    return _figure_to_image(fig)


def sweep_table(summary: pd.DataFrame) -> str:
    """A Markdown table: for every avatar and variant, its best cell (by the score metric) and that cell's per-part IoU."""
    metric = _score_metric(summary)
    parts = [c for c in summary.columns if c.startswith("best_iou_")]
    head = ["avatar", "variant", "k", "eps", "min_samples", metric, "noise", "dropped"]
    head += [p.removeprefix("best_iou_") for p in parts]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    groups = ["avatar", "variant"] if "variant" in summary else ["avatar"]
    for _, rows in summary.groupby(groups, sort=False):
        best = rows.loc[rows[metric].idxmax()]
        values = [best["avatar"], best.get("variant", "segment"), int(best["k"]), best["eps"], int(best["min_samples"])]
        values += [f"{best[metric]:.2f}", f"{best['noise_fraction']:.2f}", f"{best.get('dropped_fraction', 0.0):.2f}"]
        values += ["–" if pd.isna(best[p]) else f"{best[p]:.2f}" for p in parts]
        lines.append("| " + " | ".join(str(v) for v in values) + " |")
    return "\n".join(lines) + "\n"


def _label_colours(values: np.ndarray) -> np.ndarray:
    ids = {v: i for i, v in enumerate(np.unique(values[values >= 0]))}
    palette = np.array(categorical_colours(max(len(ids), 1)), dtype=np.float32)
    rgb = np.full((len(values), 3), 0.75, dtype=np.float32)  # noise grey
    keep = values >= 0
    rgb[keep] = palette[[ids[v] for v in values[keep]]]
    return rgb


def draw_sweep(gaussians: pd.DataFrame, rig: Rig, labels: pd.DataFrame, params: dict[str, Any]) -> PILImage.Image:
    """Channels and segments for every k side by side (the paper's bottleneck-size figure)."""
    avatar = gaussians.attrs.get(gt.ATTR_AVATAR, "")
    camera = next(iter(cameras_from_params(rig, None if rig is not None else gaussians, params).values()))
    ks = [c.removeprefix("channel_k") for c in labels.columns if c.startswith("channel_k")]
    t = rig.neutral_timestep
    rows = []
    for kind in ("channel", "segment"):
        row = []
        for k in ks:
            rgb = _label_colours(labels[f"{kind}_k{k}"].to_numpy())
            row += render_grid(
                lambda _, rgb=rgb: avatar_splats(gaussians, rig, t, rgb), [t], [camera], desc=f"{avatar} {kind} k={k}"
            )[0]
        rows.append(row)
    return contact_sheet(rows, ["channels", "segments"], [f"k={k}" for k in ks], f"{avatar}: bottleneck size k")
