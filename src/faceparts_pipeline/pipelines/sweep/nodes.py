"""Thin nodes of the sweep: one model per k, clustering re-run for every variant / eps / min_samples, then a summary.

Each row of a sweep table is one (avatar, k, variant, eps, min_samples) cell; :class:`faceparts_pipeline.hooks.SweepRunsHook`
turns the rows into MLflow child runs of the sweep's run.
"""

from __future__ import annotations

import io
import logging
from dataclasses import replace
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from PIL import Image as PILImage  # noqa: E402

from faceparts_pipeline import gaussian_table as gt  # noqa: E402
from faceparts_pipeline.parameters import parse_fields  # noqa: E402
from faceparts_pipeline.render.framing import cameras_from_params  # noqa: E402
from faceparts_pipeline.render.pictures import avatar_splats, categorical_colours, contact_sheet, render_grid  # noqa: E402
from faceparts_pipeline.rig import Rig  # noqa: E402
from faceparts_pipeline.segment.settings import segment_settings  # noqa: E402
from faceparts_pipeline.segment.sweep import prepare_sweep, sweep_k  # noqa: E402
from faceparts_pipeline.segment.sweep_grid import PARAMS_FILE, clustering_cells, sweep_settings  # noqa: E402
from faceparts_pipeline.segment.train import TrainingConfig  # noqa: E402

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
    from faceparts_pipeline.regions.settings import region_settings  # noqa: PLC0415 (MediaPipe is heavy to import)

    settings, swept = segment_settings(segment), sweep_settings(sweep)
    cells = clustering_cells(settings, swept)
    prepared = prepare_sweep(features, global_gaussians, point_cloud, rig, cells, region_settings(regions), ground_truth)
    training = replace(settings.training, **parse_fields(TrainingConfig, swept.training, PARAMS_FILE, "sweep.training"))
    rows, labels = [], {}
    for k in swept.k:
        k_rows, k_labels = sweep_k(prepared, k, cells, settings.model, training)
        rows += k_rows
        labels.update(k_labels)
        log.info("%s k=%d: %s", prepared.avatar, k, [(r["variant"], r["eps"], r["num_segments"]) for r in k_rows])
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
