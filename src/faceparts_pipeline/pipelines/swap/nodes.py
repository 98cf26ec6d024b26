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

import pandas as pd
from kedro.io.core import generate_timestamp
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam.export import write_lam
from faceparts_pipeline.regions import result_from_table, rig_with_regions
from faceparts_pipeline.render.framing import animation_camera, cameras_from_params
from faceparts_pipeline.render.pictures import animation_frames, avatar_splats, contact_sheet, render_grid, spread_timesteps
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.parts import chosen_gaussians, neutral_rig
from faceparts_pipeline.swap.transfer import TransferResult, check_topology, landing_fraction, merge_segment, transplant_rig

log = logging.getLogger(__name__)
# used where neither conf nor the command line says (``--params "swap.source=..."`` replaces the
# whole ``swap`` mapping, so these must not live only in parameters_swap.yml)
DEFAULTS = {"strategy": "replacement", "n": 2, "o": 0.3, "hair_transplant": False, "timestep": None}


def plan_transfers(params: dict[str, Any], *, avatar_ids: list[str] | None = None) -> list[dict[str, Any]]:
    """The transfers to run: ``swap.source/segments/target`` if all given, else ``swap.transfers``.

    With ``avatar_ids`` (the pipeline's), a source or target outside them is an error here: no
    per-target unit would run it.
    """
    defaults = {k: v if params.get(k) is None else params[k] for k, v in DEFAULTS.items()}
    if params.get("source") and params.get("target") and params.get("segments"):
        plan = [{"source": params["source"], "segments": params["segments"], "target": params["target"]}]
    else:
        plan = list(params.get("transfers") or [])
    out = []
    for i, item in enumerate(plan):
        transfer = {**defaults, **{k: v for k, v in item.items() if v is not None}}
        for key in ("source", "segments", "target"):
            if not transfer.get(key):
                raise ValueError(f"swap transfer {i}: parameter '{key}' is missing ({item})")
        segments = transfer["segments"]  # "mustache+left_eyebrow" (what --params can carry) or a list
        transfer["segments"] = (
            [s.strip() for s in segments.split("+") if s.strip()] if isinstance(segments, str) else [str(s) for s in segments]
        )
        if transfer["source"] == transfer["target"]:
            raise ValueError(f"swap transfer {i}: source and target are both '{transfer['source']}'")
        for key in ("source", "target") if avatar_ids is not None else ():
            _configured(avatar_ids, transfer[key])
        transfer["name"] = f"{transfer['source']}__{'+'.join(transfer['segments'])}__{transfer['target']}"
        out.append(transfer)
    if not out:
        raise ValueError("swap: no transfer given; set swap.transfers or swap.source, swap.segments and swap.target")
    return out


def _configured(avatar_ids: list[str], avatar: str) -> None:
    if avatar not in avatar_ids:
        raise ValueError(f"swap: avatar '{avatar}' is not configured (parameters 'avatars'); known: {sorted(avatar_ids)}")


def _pick_segments(segments: pd.DataFrame, wanted: list[str], avatar: str) -> list[str]:
    ids: list[str] = []
    for item in wanted:
        match = segments[(segments["segment_id"] == item) | (segments["name"] == item)]
        if match.empty:
            names = sorted(set(segments["name"]))
            raise AvatarInputError(
                f"{avatar}.segments",
                "name",
                f"swap: avatar '{avatar}' has no segment named or numbered '{item}' (names: {names}); several segments "
                f"go as swap.segments=a+b or `faceparts-pipeline swap --source {avatar} --segments a b --target <avatar>`",
            )
        ids += match["segment_id"].tolist()
    return list(dict.fromkeys(ids))


def source_piece(
    transfer: dict[str, Any], segments: pd.DataFrame, segment_gaussians: pd.DataFrame, avatar: str
) -> dict[str, Any]:
    """One transfer's piece of its source: the chosen segment ids, their names and their Gaussians."""
    chosen = _pick_segments(segments, transfer["segments"], avatar)
    return {
        "segments": chosen,
        "names": sorted(set(segments.set_index("segment_id").loc[chosen, "name"])),
        "gaussians": chosen_gaussians(segment_gaussians, chosen, avatar),
    }


def edit_avatar(
    transfer: dict[str, Any], piece: dict[str, Any], source_rig: Rig | None, point_cloud: pd.DataFrame, target_rig: Rig
) -> tuple[TransferResult, Rig]:
    """One planned transfer (a :func:`plan_transfers` item) of a :func:`source_piece` onto the target.

    Returns the merge result (its avatar named after the transfer) and the rig it animates with. The
    viewer's live preview calls this too, so what it shows is what the pipeline writes.
    """
    check_topology(source_rig, target_rig, transfer["source"], transfer["target"])
    segment = piece["gaussians"]
    result = merge_segment(point_cloud, segment, transfer["strategy"], int(transfer["n"]), float(transfer["o"]))
    edited_rig = target_rig
    if transfer["hair_transplant"]:
        edited_rig = transplant_rig(source_rig, target_rig, segment[gt.BINDING].to_numpy())
    result.merged.attrs[gt.ATTR_AVATAR] = transfer["name"]
    return result, edited_rig


def prepare_source(
    plan: list[dict[str, Any]],
    point_cloud: pd.DataFrame,
    rig: Rig | None,
    segments: pd.DataFrame,
    segment_gaussians: pd.DataFrame,
    render_params: dict[str, Any],
    *,
    avatar: str,
) -> dict[str, Any]:
    """What the planned transfers *from* ``avatar`` need of it: per transfer its chosen segments'
    Gaussians and names, the neutral rig, and the "source" row of the before/after sheets."""
    mine = [t for t in plan if t["source"] == avatar]
    if not mine:
        return {"rig": None, "transfers": {}, "source_row": None}
    transfers = {transfer["name"]: source_piece(transfer, segments, segment_gaussians, avatar) for transfer in mine}
    row = None
    if rig is not None:
        cams = list(cameras_from_params(rig, point_cloud, render_params).values())
        row = render_grid(lambda t: avatar_splats(point_cloud, rig, t), [rig.neutral_timestep], cams, desc=f"{avatar} source")
    return {"rig": neutral_rig(rig), "transfers": transfers, "source_row": row}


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
    """Every planned transfer onto ``avatar``: merged avatar (+ rig), a global PLY, per-triangle changes,
    a check, a before/after sheet, an animation and, where ``avatar`` came from a LAM archive
    (``lam_source``), the edited avatar as a LAM archive.

    ``parts`` are :func:`prepare_source`'s, one per avatar of ``sources``. Model outputs are keyed
    ``<transfer>/<file>/<version>``, Kedro's own versioned layout, the check and pictures
    ``<transfer>/<version>``, so a rerun keeps the earlier results.
    """
    version = generate_timestamp()
    by_source = dict(zip(sources, parts, strict=True))
    outputs: tuple[dict, ...] = tuple({} for _ in range(8))
    merged_plys, merged_rigs, global_plys, changes, checks, sheets, animations, lam_archives = outputs
    mine = [t for t in plan if t["target"] == avatar]
    if not mine:
        return outputs
    part_regions: dict[str, list[str]] = {}
    for region, part in semantic["regions"].items():
        part_regions.setdefault(part, []).append(region)
    regioned = rig_with_regions(rig, result_from_table(regions, f"{avatar}.regions")) if rig is not None else None
    for transfer in mine:
        source, target, name = transfer["source"], transfer["target"], transfer["name"]
        src = by_source[source]
        piece = src["transfers"][name]
        chosen, segment = piece["segments"], piece["gaussians"]
        result, edited_rig = edit_avatar(transfer, piece, src["rig"], point_cloud, rig)
        timestep = edited_rig.neutral_timestep if transfer.get("timestep") is None else int(transfer["timestep"])
        world = globalize(result.merged, edited_rig, timestep).drop(columns=gt.BINDING)
        world.attrs.update({gt.ATTR_FRAME: "global"})
        names = set(piece["names"])
        expected = sorted({r for n in names for r in part_regions.get(n, []) if r in regioned.regions})
        check = {
            "source": source,
            "target": target,
            "segments": chosen,
            "names": sorted(names),
            "strategy": transfer["strategy"],
            "transferred": len(result.transferred),
            "removed": int(result.changes["removed"].sum()),
            "dimmed": int(result.changes["dimmed"].sum()),
            "expected_regions": expected,
            "landing_fraction": landing_fraction(segment[gt.BINDING].to_numpy(), regioned, expected) if expected else None,
            "hair_transplant": bool(transfer["hair_transplant"]),
            "n": int(transfer["n"]),
            "o": float(transfer["o"]),
            "version": version,
        }
        if not expected:
            check["landing_note"] = (
                f"no landing check: the target has no regions for {sorted(names)} (it has {sorted(regioned.regions) or 'none'})"
            )
        landing = f"{100 * check['landing_fraction']:.1f}% land in {expected}" if expected else check["landing_note"]
        log.info(
            "%s: %d Gaussians in, %d removed, %d dimmed; %s",
            name,
            *(check[k] for k in ("transferred", "removed", "dimmed")),
            landing,
        )
        merged_plys[f"{name}/point_cloud.ply/{version}"] = result.merged
        merged_rigs[f"{name}/rig.npz/{version}"] = edited_rig
        global_plys[f"{name}/global.ply/{version}"] = world
        changes[f"{name}/changes.parquet/{version}"] = result.changes
        checks[f"{name}/{version}"] = check
        if lam_source is not None:
            lam_archives[f"{name}/lam.zip/{version}"] = write_lam(
                result.merged, edited_rig, lam_source["data"], lam_source["source"], name=name
            )
        sheet, animation = draw_transfer(transfer, result.merged, edited_rig, point_cloud, rig, src["source_row"], render_params)
        sheets[f"{name}/{version}"], animations[f"{name}/{version}"] = sheet, animation
    return outputs


def draw_transfer(  # noqa: PLR0913
    transfer: dict[str, Any],
    edited: pd.DataFrame,
    edited_rig: Rig,
    target_table: pd.DataFrame,
    target_rig: Rig,
    source_row: list[list[Any]],
    params: dict[str, Any],
) -> tuple[PILImage.Image, list[PILImage.Image]]:
    """Before/after contact sheet (the source on top) and an animation of one edited avatar."""
    name, source, target = transfer["name"], transfer["source"], transfer["target"]
    cameras = cameras_from_params(target_rig, target_table, params)
    timesteps = spread_timesteps(target_rig.num_timesteps, int(params["sheet_timesteps"]))[:3]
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
