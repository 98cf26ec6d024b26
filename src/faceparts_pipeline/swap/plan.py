"""Swap planning: which transfers a run makes, which segments of a source go, and one transfer merged.

One piece of code for every way in: the swap pipeline's nodes, the ``faceparts-pipeline swap`` command
and the viewer's live preview all plan with :func:`plan_transfers`, pick with :func:`source_piece` and
merge with :func:`edit_avatar`, so what the viewer shows is what the pipeline writes.
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal

import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.parameters import SettingsError, code_only, from_mapping, run_list, setting
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.parts import chosen_gaussians
from faceparts_pipeline.swap.transfer import TransferResult, check_topology, merge_segment, transplant_rig

PROJECT_COMMAND = "faceparts-pipeline"  # the console script (pyproject's [project.scripts])
PARAMS_FILE = "parameters_swap.yml"
# what a transfer takes from the swap block where it names none of its own (the fields of SwapSettings)
SHARED = ("strategy", "n", "o", "hair_transplant", "timestep")


@dataclass(frozen=True)
class TransferSettings:
    """One item of ``swap.transfers``: its avatars and segments, and any shared setting of its own (None: the block's)."""

    source: str | None = setting(None)
    segments: tuple[str, ...] | str | None = setting(None)  # "a+b" (what --params can carry) or a list
    target: str | None = setting(None)
    strategy: Literal["replacement", "overlap"] | None = code_only(None)
    n: int | None = code_only(None, ge=0)
    o: float | None = code_only(None, ge=0, le=1)
    hair_transplant: bool | None = code_only(None)
    timestep: int | None = code_only(None, ge=0)


@dataclass(frozen=True)
class SwapSettings:
    """The ``swap`` block: one transfer named by ``source`` / ``segments`` / ``target``, or the list ``transfers``.

    The defaults live here, not only in parameters_swap.yml: ``--params "swap.source=..."`` replaces the whole
    ``swap`` mapping."""

    source: str | None = setting(None)
    segments: tuple[str, ...] | str | None = setting(None)  # semantic names or segment ids (c1_s0)
    target: str | None = setting(None)
    # replacement: drop a target triangle's own Gaussians when more than n segment Gaussians land in it;
    # overlap: the target's Gaussians in receiving triangles keep o x their opacity
    strategy: Literal["replacement", "overlap"] = setting("replacement")
    n: int = setting(2, ge=0)
    o: float = setting(0.3, ge=0, le=1)
    hair_transplant: bool = setting(False)  # also move the target mesh under the segment to the source's shape
    timestep: int | None = setting(None, ge=0)  # timestep of the global PLY written for viewers (None: neutral)
    transfers: tuple[TransferSettings, ...] = run_list(())


def swap_settings(params: Mapping[str, Any] | SwapSettings | None) -> SwapSettings:
    """The ``swap`` block as :class:`SwapSettings` (settings already parsed pass through); None values leave the
    default in place."""
    if isinstance(params, SwapSettings):
        return params
    return from_mapping(SwapSettings, {k: v for k, v in (params or {}).items() if v is not None}, PARAMS_FILE, "swap")


# `kedro run --params` key -> `faceparts-pipeline swap` option, for the suggested command
SWAP_OPTIONS = {
    "source": "--source",
    "target": "--target",
    "strategy": "--strategy",
    "n": "--n",
    "o": "--o",
    "timestep": "--timestep",
}
SEGMENT_SEPARATORS = re.compile(r"[+,]")


def plan_transfers(params: Mapping[str, Any] | SwapSettings, *, avatar_ids: list[str] | None = None) -> list[dict[str, Any]]:
    """The transfers to run: ``swap.source/segments/target`` if all given, else ``swap.transfers``.

    With ``avatar_ids`` (the pipeline's), a source or target outside them is an error here: no
    per-target unit would run it.
    """
    settings = swap_settings(params)
    defaults = {k: getattr(settings, k) for k in SHARED}
    single = bool(settings.source and settings.target and settings.segments)
    plan = [TransferSettings(settings.source, settings.segments, settings.target)] if single else list(settings.transfers)
    out = []
    for i, spec in enumerate(plan):
        where = "swap" if single else f"swap.transfers[{i}]"
        item = {f.name: getattr(spec, f.name) for f in fields(spec) if getattr(spec, f.name) is not None}
        transfer = {**defaults, **item}
        for key in ("source", "segments", "target"):
            if not transfer.get(key):
                raise SettingsError(PARAMS_FILE, f"{where}.{key}", "a value: a transfer names its source, segments and target")
        segments = transfer["segments"]  # "mustache+left_eyebrow" (what --params can carry) or a list
        transfer["segments"] = (
            [s.strip() for s in segments.split("+") if s.strip()] if isinstance(segments, str) else [str(s) for s in segments]
        )
        if transfer["source"] == transfer["target"]:
            raise SettingsError(PARAMS_FILE, f"{where}.target", "an avatar other than the source", transfer["target"])
        for key in ("source", "target") if avatar_ids is not None else ():
            _configured(avatar_ids, transfer[key])
        transfer["name"] = f"{transfer['source']}__{'+'.join(transfer['segments'])}__{transfer['target']}"
        out.append(transfer)
    if not out:
        raise SettingsError(
            PARAMS_FILE, "swap.transfers", "at least one transfer (or swap.source, swap.segments and swap.target)"
        )
    return out


def _configured(avatar_ids: list[str], avatar: str) -> None:
    if avatar not in avatar_ids:
        raise ValueError(f"swap: avatar '{avatar}' is not configured (parameters 'avatars'); known: {sorted(avatar_ids)}")


def pick_segments(segments: pd.DataFrame, wanted: list[str], avatar: str) -> list[str]:
    """Segment ids of ``avatar`` for each wanted name or id, in order, each once (an unknown one names the known)."""
    ids: list[str] = []
    for item in wanted:
        match = segments[(segments["segment_id"] == item) | (segments["name"] == item)]
        if match.empty:
            names = sorted(set(segments["name"]))
            raise AvatarInputError(
                f"{avatar}.segments",
                "name",
                f"swap: avatar '{avatar}' has no segment named or numbered '{item}' (names: {names}); several segments "
                f"go as swap.segments=a+b or `{PROJECT_COMMAND} swap --source {avatar} --segments a b --target <avatar>`",
            )
        ids += match["segment_id"].tolist()
    return list(dict.fromkeys(ids))


def source_piece(
    transfer: dict[str, Any], segments: pd.DataFrame, segment_gaussians: pd.DataFrame, avatar: str
) -> dict[str, Any]:
    """One transfer's piece of its source: the chosen segment ids, their names and their Gaussians."""
    chosen = pick_segments(segments, transfer["segments"], avatar)
    return {
        "segments": chosen,
        "names": sorted(set(segments.set_index("segment_id").loc[chosen, "name"])),
        "gaussians": chosen_gaussians(segment_gaussians, chosen, avatar),
    }


def edit_avatar(
    transfer: dict[str, Any], piece: dict[str, Any], source_rig: Rig | None, point_cloud: pd.DataFrame, target_rig: Rig
) -> tuple[TransferResult, Rig]:
    """One planned transfer (a :func:`plan_transfers` item) of a :func:`source_piece` onto the target.

    Returns the merge result (its avatar named after the transfer) and the rig it animates with.
    """
    check_topology(source_rig, target_rig, transfer["source"], transfer["target"])
    segment = piece["gaussians"]
    result = merge_segment(point_cloud, segment, transfer["strategy"], int(transfer["n"]), float(transfer["o"]))
    edited_rig = target_rig
    if transfer["hair_transplant"]:
        edited_rig = transplant_rig(source_rig, target_rig, segment[gt.BINDING].to_numpy())
    result.merged.attrs[gt.ATTR_AVATAR] = transfer["name"]
    return result, edited_rig


def split_segments(values: list[str] | tuple[str, ...] | str) -> list[str]:
    """Segment names from ``a b``, ``a+b`` or ``a,b`` (any mix), brackets and quotes dropped, order kept."""
    items = [values] if isinstance(values, str) else list(values)
    names = [part.strip(" []'\"") for item in items for part in SEGMENT_SEPARATORS.split(str(item))]
    return list(dict.fromkeys(n for n in names if n))


def swap_command_line(pairs: dict[str, str], segments: list[str]) -> str:
    """The ``faceparts-pipeline swap`` command equivalent to ``--params`` key=value pairs (placeholders where missing)."""
    words = [PROJECT_COMMAND, "swap", "--source", pairs.get("swap.source", "<source>"), "--segments", *segments]
    words += ["--target", pairs.get("swap.target", "<target>")]
    for key, option in SWAP_OPTIONS.items():
        if key not in ("source", "target") and f"swap.{key}" in pairs:
            words += [option, pairs[f"swap.{key}"]]
    if str(pairs.get("swap.hair_transplant", "")).lower() == "true":
        words.append("--hair-transplant")
    rest = [f"{k}={v}" for k, v in pairs.items() if not k.startswith("swap.")]
    if rest:
        words += ["--params", ",".join(rest)]
    return shlex.join(words)
