"""Thin nodes over :mod:`faceparts_pipeline.swap`, one unit per source and one per target avatar.

The transfers are chosen at run time (``--params "swap.source=...,swap.segments=[beard],..."``)
among the configured avatars. Each avatar's ``prepare_source`` node cuts what its transfers need
of it (chosen segments, neutral rig, the source row of the pictures) into a small in-memory
part; each avatar's ``transfer_onto`` node loads only that target and the parts, runs every
transfer onto it and draws them. On a cluster every target is its own task, and no task holds
every avatar. The outputs are partitioned by transfer name.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
import pandas as pd
from kedro.io.core import generate_timestamp
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam.export import write_lam
from faceparts_pipeline.parameters import from_mapping
from faceparts_pipeline.regions import result_from_table, rig_with_regions
from faceparts_pipeline.regions.find import RegionResult
from faceparts_pipeline.render.framing import RenderSettings, animation_camera, cameras_from_params, render_settings
from faceparts_pipeline.render.pictures import animation_frames, avatar_splats, contact_sheet, render_grid, spread_timesteps
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.cluster import PARAMS_SOURCE as PARAMS_FILE
from faceparts_pipeline.segment.region_split import SemanticSettings
from faceparts_pipeline.swap.check import describe_check, regions_by_part, transfer_check
from faceparts_pipeline.swap.parts import neutral_rig
from faceparts_pipeline.swap.plan import edit_avatar, source_piece

log = logging.getLogger(__name__)
# the model outputs of a transfer, in transfer_onto's order (its check and pictures follow)
MODEL_FILES = ("point_cloud.ply", "rig.npz", "global.ply", "changes.parquet")


def prepare_source(
    plan: list[dict[str, Any]],
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    regions: pd.DataFrame,
    segments: pd.DataFrame,
    segment_gaussians: pd.DataFrame,
    render_params: dict[str, Any],
    *,
    avatar: str,
) -> dict[str, Any]:
    """What the planned transfers *from* ``avatar`` need of it: per transfer its chosen segments'
    Gaussians and names, the neutral rig, the region of each of its faces, and the "source" row of the
    before/after sheets."""
    mine = [t for t in plan if t["source"] == avatar]
    if not mine:
        return {"rig": None, "transfers": {}, "source_row": None, "face_regions": None}
    transfers = {transfer["name"]: source_piece(transfer, segments, segment_gaussians, avatar) for transfer in mine}
    row = None
    if rig is not None:
        cams = list(cameras_from_params(rig, point_cloud, render_params).values())
        row = render_grid(lambda t: avatar_splats(point_cloud, rig, t), [rig.neutral_timestep], cams, desc=f"{avatar} source")
    face_regions = _face_labels(result_from_table(regions, f"{avatar}.regions")) if rig is not None else None
    return {"rig": neutral_rig(rig), "transfers": transfers, "source_row": row, "face_regions": face_regions}


def _face_labels(found: RegionResult) -> np.ndarray | None:
    """The region of every face (a rigged avatar's ``find_regions`` result; None for a per-Gaussian one)."""
    return found.labels if found.kind == "face" else None


def transfer_onto(
    plan: list[dict[str, Any]],
    semantic: dict[str, Any],
    render_params: dict[str, Any],
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    regions: pd.DataFrame,
    lam_source: dict[str, Any] | None,
    *parts: dict[str, Any],
    avatar: str,
    sources: list[str],
) -> tuple[dict, dict, dict, dict, dict, dict, dict, dict]:
    """Every planned transfer onto ``avatar`` (``parts``: :func:`prepare_source`'s, one per avatar of ``sources``).

    Outputs: merged avatar, rig, global PLY, per-triangle changes keyed ``<transfer>/<file>/<version>`` (Kedro's
    versioned layout), then check, before/after sheet, animation keyed ``<transfer>/<version>``: reruns keep both;
    last, where ``avatar`` came from a LAM archive (``lam_source``), the edited avatar as a LAM archive
    (``<transfer>/lam.zip/<version>``).
    """
    version = generate_timestamp()
    by_source = dict(zip(sources, parts, strict=True))
    outputs: tuple[dict, ...] = tuple({} for _ in range(8))
    mine = [t for t in plan if t["target"] == avatar]
    if not mine:
        return outputs
    part_regions = regions_by_part(from_mapping(SemanticSettings, semantic, PARAMS_FILE, "segment.semantic").regions)
    render = render_settings(render_params)
    found = result_from_table(regions, f"{avatar}.regions") if rig is not None else None
    regioned = rig_with_regions(rig, found) if found is not None else None
    target_faces = _face_labels(found) if found is not None else None
    for transfer in mine:
        name, src = transfer["name"], by_source[transfer["source"]]
        piece = src["transfers"][name]
        result, edited_rig = edit_avatar(transfer, piece, src["rig"], point_cloud, rig)
        timestep = edited_rig.neutral_timestep if transfer.get("timestep") is None else int(transfer["timestep"])
        faces = None if src.get("face_regions") is None or target_faces is None else (src["face_regions"], target_faces)
        check = transfer_check(transfer, piece, result, regioned, part_regions, version, faces)
        log.info("%s: %s", name, describe_check(check))
        sheet, animation = draw_transfer(transfer, result.merged, edited_rig, point_cloud, rig, src["source_row"], render)
        models = (result.merged, edited_rig, _global_table(result.merged, edited_rig, timestep), result.changes)
        for out, file, value in zip(outputs, MODEL_FILES, models, strict=False):  # the first four outputs
            out[f"{name}/{file}/{version}"] = value
        for out, value in zip(outputs[len(MODEL_FILES) : -1], (check, sheet, animation), strict=True):
            out[f"{name}/{version}"] = value
        if lam_source is not None:
            outputs[-1][f"{name}/lam.zip/{version}"] = write_lam(
                result.merged, edited_rig, lam_source["data"], lam_source["source"], name=name
            )
    return outputs


def _global_table(table: pd.DataFrame, rig: Rig, timestep: int) -> pd.DataFrame:
    """The edited avatar as a plain global 3DGS table at ``timestep`` (for viewers)."""
    world = globalize(table, rig, timestep).drop(columns=gt.BINDING)
    world.attrs.update({gt.ATTR_FRAME: "global"})
    return world


def draw_transfer(  # noqa: PLR0913
    transfer: dict[str, Any],
    edited: pd.DataFrame,
    edited_rig: Rig,
    target_table: pd.DataFrame,
    target_rig: Rig,
    source_row: list[list[Any]],
    params: RenderSettings,
) -> tuple[PILImage.Image, list[PILImage.Image]]:
    """Before/after contact sheet (the source on top) and an animation of one edited avatar."""
    name, source, target = transfer["name"], transfer["source"], transfer["target"]
    cameras = cameras_from_params(target_rig, target_table, params)
    timesteps = spread_timesteps(target_rig.num_timesteps, params.sheet_timesteps)[:3]
    cams = list(cameras.values())
    rows = list(source_row)
    labels = [f"source {source}"]
    for t in timesteps:
        rows += render_grid(lambda t: avatar_splats(target_table, target_rig, t), [t], cams, desc=f"{name} before")
        rows += render_grid(lambda t: avatar_splats(edited, edited_rig, t), [t], cams, desc=f"{name} after")
        labels += [f"before t={t}", f"after t={t}"]
    sheet = contact_sheet(rows, labels, list(cameras), f"{'+'.join(transfer['segments'])}: {source} -> {target}")
    camera = animation_camera(target_rig, target_table, params)
    return sheet, animation_frames(edited, edited_rig, camera, caption=name)
