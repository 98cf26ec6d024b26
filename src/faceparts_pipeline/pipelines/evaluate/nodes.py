"""Thin nodes over :mod:`faceparts_pipeline.evaluate`: one unit per target avatar, then Table 1.

Each avatar's ``prepare_evaluation_source`` cuts what the plan's transfers need of it as a source
(the chosen segments' Gaussians, its neutral rig) into a small in-memory part; each target's
``render_evaluation`` renders its original and every edit of it from its own data and those parts,
``read_faces`` runs the face models over them; ``gather_readings`` onwards is the reduce step.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline.evaluate.protocol import TRANSFER, plan_pairs, resolve_settings
from faceparts_pipeline.evaluate.readings import READING_COLUMNS, FaceModels, read_faces
from faceparts_pipeline.evaluate.render_set import render_evaluation_set
from faceparts_pipeline.evaluate.report import OVERALL, frame_scores, table1, table1_markdown
from faceparts_pipeline.render.pictures import contact_sheet
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.parts import neutral_rig

log = logging.getLogger(__name__)
REPORT_PATH = "data/08_reporting/evaluation/table1.md"


def plan_evaluation(params: dict[str, Any], *data: Any, avatar_ids: list[str]) -> list[dict[str, Any]]:
    """Every chosen class segment onto every other rigged avatar, plus control and reference pairs.

    ``data`` is every avatar's segments, then every avatar's rig; plain 3DGS captures (no rig) cannot
    take or give a transplanted part, so they are left out of the protocol, and the log says so.
    """
    settings = resolve_settings(params)
    segments, rigs = dict(zip(avatar_ids, data[: len(avatar_ids)], strict=True)), data[len(avatar_ids) :]
    plain = [a for a, rig in zip(avatar_ids, rigs, strict=True) if rig is None]
    if plain:
        log.warning("evaluate: leaving out %s: plain 3DGS avatars (no rig) cannot take part in a transfer", plain)
    rigged = [a for a in avatar_ids if a not in plain]
    plan = plan_pairs(rigged, {a: segments[a] for a in rigged}, settings)
    kinds = pd.Series([p["kind"] for p in plan]).value_counts().to_dict()
    log.info("evaluate (%s profile): %s pairs over %s", settings.profile, kinds, avatar_ids)
    return plan


def prepare_source(
    plan: list[dict[str, Any]], rig: Rig | None, segment_gaussians: pd.DataFrame, *, avatar: str
) -> dict[str, Any]:
    """What the plan's transfers from ``avatar`` need of it: its neutral rig and the Gaussians of the chosen segments."""
    chosen = sorted({s for p in plan if p["kind"] == TRANSFER and p["source"] == avatar for s in p["segments"]})
    if not chosen:
        return {"rig": None, "segment_gaussians": None}
    members = segment_gaussians[segment_gaussians["segment_id"].isin(chosen)].reset_index(drop=True)
    members.attrs = dict(segment_gaussians.attrs)
    return {"rig": neutral_rig(rig), "segment_gaussians": members}


def render_target(
    plan: list[dict[str, Any]],
    params: dict[str, Any],
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    *parts: dict[str, Any],
    avatar: str,
    sources: list[str],
) -> dict[str, Callable[[], PILImage.Image]]:
    """Renders of ``avatar``'s original and of every edit of it at the protocol's timestamps and views."""
    mine = [p for p in plan if p["target"] == avatar]
    if not mine:
        return {}
    data = {a: part for a, part in zip(sources, parts, strict=True)} | {avatar: {"point_cloud": point_cloud, "rig": rig}}
    frames = render_evaluation_set(mine, data.__getitem__, resolve_settings(params), originals=[avatar])
    return {key: partial(_as_image, frame) for key, frame in frames.items()}  # saved lazily, one by one


def _as_image(frame: Callable[[], np.ndarray]) -> PILImage.Image:
    return PILImage.fromarray(frame())


def read_evaluation_faces(renders: dict[str, Any], params: dict[str, Any]) -> tuple[pd.DataFrame, dict[str, str]]:
    """Identity, expression, pose and Inception readings of one target's renders, and the models' names."""
    if not renders:
        return pd.DataFrame(columns=READING_COLUMNS), {}
    models = FaceModels.load(resolve_settings(params).identity_model)
    try:
        readings = read_faces(renders, models)
    finally:
        models.close()
    log.info(
        "evaluate: %d renders; %s found no face in %d, %s in %d",
        len(readings),
        models.identity.name,
        int((~readings["face_found"]).sum()),
        models.analysis.name,
        int((~readings["landmarks_found"]).sum()),
    )
    return readings, models.names()


def gather_readings(*data: Any) -> tuple[pd.DataFrame, dict[str, str]]:
    """Every target's readings as one table (ordered by render key) and the models' names."""
    half = len(data) // 2
    tables, names = data[:half], [n for n in data[half:] if n]
    if not names:
        raise ValueError("evaluate: no avatar had anything to render")
    readings = pd.concat([t for t in tables if len(t)], ignore_index=True).sort_values("key", ignore_index=True)
    return readings[READING_COLUMNS], names[0]


def score_evaluation(plan: list[dict[str, Any]], readings: pd.DataFrame, models: dict[str, str]) -> pd.DataFrame:
    """Per-frame ID, AED and APD of every pair, naming the models."""
    frames = frame_scores(plan, readings)
    frames["id_model"], frames["aed_apd_model"] = models["ID"], models["AED/APD"]
    return frames


def _slug(label: str) -> str:
    return label.split(":", maxsplit=1)[0].strip().lower().replace(" ", "_")


def report_evaluation(
    frames: pd.DataFrame, readings: pd.DataFrame, plan: list[dict[str, Any]], models: dict[str, str], params: dict[str, Any]
) -> tuple[pd.DataFrame, str, dict[str, Any]]:
    """Table 1 as a table, as Markdown and as MLflow metrics (``<class>.<metric>``)."""
    settings = resolve_settings(params)
    table = table1(frames, readings, plan)
    markdown = table1_markdown(table, models, settings)
    metrics = {}
    columns = ("aed_mean", "aed_std", "apd_mean", "apd_std", "id_mean", "id_std", "fid", "kid", "id_missed", "aed_apd_missed")
    for _, row in table.iterrows():
        for column in columns:
            if not np.isnan(row[column]):
                metrics[f"{_slug(row['segment'])}.{column}"] = {"value": float(row[column]), "step": 0}
    for metric, name in models.items():
        table[f"{metric.split('/')[0].lower()}_model"] = name
    overall = table.set_index("segment").loc[OVERALL]
    log.info(
        "evaluate: overall ID %.3f, AED %.3f, APD %.3f, FID %.2f over %d transfers; report: %s",
        overall["id_mean"], overall["aed_mean"], overall["apd_mean"], overall["fid"], overall["pairs"], REPORT_PATH,
    )  # fmt: skip
    return table, markdown, metrics


def draw_evaluation(plan: list[dict[str, Any]], frames: pd.DataFrame, *per_target: dict[str, Any]) -> PILImage.Image:
    """Original and edited renders of the first pair of every class at every view, with the pair's mean ID."""
    renders = {k: v for target in per_target for k, v in target.items()}
    first: dict[str, dict[str, Any]] = {}
    for pair in plan:
        if pair["kind"] == TRANSFER:
            first.setdefault(pair["class"], pair)
    first = list(first.values())
    if not first:
        raise ValueError("evaluate: no transfer pair to draw")
    frame_names = sorted({k.rsplit("/", 1)[1] for k in renders if k.startswith(f"original/{first[0]['target']}/")})
    middle = frame_names[len(frame_names) // 2].split("_", 1)[0]  # a mid-sequence timestep, every view
    shown = [f for f in frame_names if f.startswith(middle + "_")]
    ids = frames.groupby("pair")["id"].mean()
    grid, labels = [], []
    for pair in first:
        row = []
        for f in shown:
            row.append(np.asarray(_load(renders[f"original/{pair['target']}/{f}"]).convert("RGB")))
            row.append(np.asarray(_load(renders[f"edited/{pair['name']}/{f}"]).convert("RGB")))
        grid.append(row)
        labels.append(f"{pair['class']}: {pair['source']} -> {pair['target']}, ID {ids.get(pair['name'], float('nan')):.2f}")
    columns = [c for f in shown for c in (f"{f.split('_', 1)[1]} original", "edited")]
    return contact_sheet(grid, labels, columns, f"evaluate: one pair per class at {middle} (mean ID over its frames)")


def _load(value: Any) -> PILImage.Image:
    return value() if callable(value) else value
