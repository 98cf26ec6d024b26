"""Thin nodes over :mod:`faceparts_pipeline.swap`.

The transfers are chosen at run time (``--params "swap.source=...,swap.segments=[beard],..."``)
among the configured avatars, whose point clouds, rigs and segment catalogs the nodes receive;
the outputs are partitioned by transfer name.
"""

from __future__ import annotations

import logging
from typing import Any

import pandas as pd
from kedro.io.core import generate_timestamp
from PIL import Image as PILImage

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.avatar_inputs import unpack_avatars
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.regions import result_from_table, rig_with_regions
from faceparts_pipeline.render.framing import animation_camera, cameras_from_params
from faceparts_pipeline.render.pictures import animation_frames, avatar_splats, contact_sheet, render_grid, spread_timesteps
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segments_table
from faceparts_pipeline.swap.transfer import TransferResult, check_topology, landing_fraction, merge_segment, transplant_rig

log = logging.getLogger(__name__)
# used where neither conf nor the command line says (``--params "swap.source=..."`` replaces the
# whole ``swap`` mapping, so these must not live only in parameters_swap.yml)
DEFAULTS = {"strategy": "replacement", "n": 2, "o": 0.3, "hair_transplant": False, "timestep": None}


def plan_transfers(params: dict[str, Any]) -> list[dict[str, Any]]:
    """The transfers to run: ``swap.source/segments/target`` if all given, else ``swap.transfers``."""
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
        transfer["name"] = f"{transfer['source']}__{'+'.join(transfer['segments'])}__{transfer['target']}"
        out.append(transfer)
    if not out:
        raise ValueError("swap: no transfer given; set swap.transfers or swap.source, swap.segments and swap.target")
    return out


def _avatar(avatars: dict[str, dict[str, Any]], avatar: str) -> dict[str, Any]:
    if avatar not in avatars:
        raise ValueError(f"swap: avatar '{avatar}' is not configured (parameters 'avatars'); known: {sorted(avatars)}")
    return avatars[avatar]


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


def edit_avatar(
    transfer: dict[str, Any], src: dict[str, Any], tgt: dict[str, Any]
) -> tuple[TransferResult, Rig, pd.DataFrame, list[str]]:
    """One planned transfer (a :func:`plan_transfers` item) on the source's and target's catalog data.

    Returns the merge result (its avatar named after the transfer), the rig it animates with, the
    segment's Gaussians and the chosen segment ids. The viewer's live preview calls this too, so
    what it shows is what the pipeline writes.
    """
    source, target = transfer["source"], transfer["target"]
    source_rig, target_rig = src["rig"], tgt["rig"]
    check_topology(source_rig, target_rig, source, target)
    chosen = _pick_segments(src["segments"], transfer["segments"], source)
    segment = segments_table(src["segment_gaussians"], chosen, source)
    result = merge_segment(tgt["point_cloud"], segment, transfer["strategy"], int(transfer["n"]), float(transfer["o"]))
    rig = transplant_rig(source_rig, target_rig, segment[gt.BINDING].to_numpy()) if transfer["hair_transplant"] else target_rig
    result.merged.attrs[gt.ATTR_AVATAR] = transfer["name"]
    return result, rig, segment, chosen


def run_transfers(
    plan: list[dict[str, Any]], semantic: dict[str, Any], *data: Any, avatar_ids: list[str]
) -> tuple[dict, dict, dict, dict, dict]:
    """Every planned transfer: merged avatar (+ rig), a global PLY, per-triangle changes, a check.

    Model outputs are keyed ``<transfer>/<file>/<version>``, Kedro's own versioned layout, and the
    check ``<transfer>/<version>``, so a rerun keeps the earlier results.
    """
    version = generate_timestamp()
    merged_plys, merged_rigs, global_plys, changes, checks = {}, {}, {}, {}, {}
    part_regions: dict[str, list[str]] = {}
    for region, part in semantic["regions"].items():
        part_regions.setdefault(part, []).append(region)
    avatars = unpack_avatars(avatar_ids, data)
    for transfer in plan:
        source, target, name = transfer["source"], transfer["target"], transfer["name"]
        src, tgt = _avatar(avatars, source), _avatar(avatars, target)
        regioned = rig_with_regions(tgt["rig"], result_from_table(tgt["regions"], f"{target}.regions"))
        result, rig, segment, chosen = edit_avatar(transfer, src, tgt)
        segments = src["segments"]
        timestep = rig.neutral_timestep if transfer.get("timestep") is None else int(transfer["timestep"])
        world = globalize(result.merged, rig, timestep).drop(columns=gt.BINDING)
        world.attrs.update({gt.ATTR_FRAME: "global"})
        names = set(segments.set_index("segment_id").loc[chosen, "name"])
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
        merged_rigs[f"{name}/rig.npz/{version}"] = rig
        global_plys[f"{name}/global.ply/{version}"] = world
        changes[f"{name}/changes.parquet/{version}"] = result.changes
        checks[f"{name}/{version}"] = check
    return merged_plys, merged_rigs, global_plys, changes, checks


def latest_key(partitions: dict[str, Any], name: str) -> str:
    """The newest ``<name>/<file>/<version>`` partition key (versions are timestamps: they sort)."""
    keys = sorted(k for k in partitions if k.split("/")[0] == name)
    if not keys:
        raise ValueError(f"swap: no saved result for transfer '{name}'")
    return keys[-1]


def latest_version(partitions: dict[str, Any], name: str) -> Any:
    """The newest ``<name>/<file>/<version>`` partition, loaded."""
    value = partitions[latest_key(partitions, name)]
    return value() if callable(value) else value


def draw_transfers(
    plan: list[dict[str, Any]], merged_plys: dict, merged_rigs: dict, params: dict[str, Any], *data: Any, avatar_ids: list[str]
) -> tuple[dict[str, PILImage.Image], dict[str, list[PILImage.Image]]]:
    """Before/after contact sheets and an animation of each edited avatar, keyed ``<transfer>/<version>`` like the check."""
    avatars = unpack_avatars(avatar_ids, data)
    sheets, animations = {}, {}
    for transfer in plan:
        name, source, target = transfer["name"], transfer["source"], transfer["target"]
        edited, edited_rig = latest_version(merged_plys, name), latest_version(merged_rigs, name)
        key = f"{name}/{latest_key(merged_plys, name).split('/')[-1]}"  # the version of the edit drawn
        target_table, target_rig = avatars[target]["point_cloud"], avatars[target]["rig"]
        source_table, source_rig = avatars[source]["point_cloud"], avatars[source]["rig"]
        cameras = cameras_from_params(target_rig, target_table, params)
        source_cams = list(cameras_from_params(source_rig, source_table, params).values())
        timesteps = spread_timesteps(target_rig.num_timesteps, int(params["sheet_timesteps"]))[:3]
        cams = list(cameras.values())
        rows = render_grid(
            lambda t: avatar_splats(source_table, source_rig, t),
            [source_rig.neutral_timestep],
            source_cams,
            desc=f"{name} source",
        )
        labels = [f"source {source}"]
        for t in timesteps:
            rows += render_grid(lambda t: avatar_splats(target_table, target_rig, t), [t], cams, desc=f"{name} before")
            rows += render_grid(lambda t: avatar_splats(edited, edited_rig, t), [t], cams, desc=f"{name} after")
            labels += [f"before t={t}", f"after t={t}"]
        sheets[key] = contact_sheet(rows, labels, list(cameras), f"{'+'.join(transfer['segments'])}: {source} -> {target}")
        camera = animation_camera(target_rig, target_table, params)
        animations[key] = animation_frames(edited, edited_rig, camera, caption=name)
    return sheets, animations
