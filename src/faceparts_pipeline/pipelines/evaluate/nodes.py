"""Thin nodes over :mod:`faceparts_pipeline.evaluate`."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image as PILImage

from faceparts_pipeline.evaluate.protocol import plan_pairs, resolve_settings
from faceparts_pipeline.evaluate.readings import FaceModels, read_faces
from faceparts_pipeline.evaluate.render_set import render_evaluation_set
from faceparts_pipeline.evaluate.report import OVERALL, frame_scores, table1, table1_markdown
from faceparts_pipeline.pipelines.swap.nodes import unpack_avatars

log = logging.getLogger(__name__)
REPORT_PATH = "data/08_reporting/evaluation/table1.md"


def plan_evaluation(params: dict[str, Any], *segments: pd.DataFrame, avatar_ids: list[str]) -> list[dict[str, Any]]:
    """Every chosen class segment onto every other avatar, plus control and reference pairs."""
    settings = resolve_settings(params)
    plan = plan_pairs(avatar_ids, dict(zip(avatar_ids, segments, strict=True)), settings)
    kinds = pd.Series([p["kind"] for p in plan]).value_counts().to_dict()
    log.info("evaluate (%s profile): %s pairs over %s", settings["profile"], kinds, avatar_ids)
    return plan


def render_evaluation(
    plan: list[dict[str, Any]], params: dict[str, Any], *data: Any, avatar_ids: list[str]
) -> dict[str, PILImage.Image]:
    """Renders of originals (once each) and edited avatars at the protocol's timestamps and views."""
    avatars = unpack_avatars(avatar_ids, data)
    images = render_evaluation_set(plan, avatars.__getitem__, resolve_settings(params))
    return {key: PILImage.fromarray(rgb) for key, rgb in images.items()}


def read_evaluation_faces(renders: dict[str, Any], params: dict[str, Any]) -> tuple[pd.DataFrame, dict[str, str]]:
    """Identity, expression, pose and Inception readings of every render, and the models' names."""
    models = FaceModels.load(resolve_settings(params)["identity_model"])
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
