"""What a transfer did, and whether it landed where its part belongs on the target (``ground_truth_check.json``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.rig import Rig
from faceparts_pipeline.swap.transfer import TransferResult, landing_fraction, same_region_fraction


def regions_by_part(semantic_regions: dict[str, str]) -> dict[str, list[str]]:
    """The regions each semantic part is named from (``segment.semantic.regions`` turned round)."""
    out: dict[str, list[str]] = {}
    for region, part in semantic_regions.items():
        out.setdefault(part, []).append(region)
    return out


def transfer_check(
    transfer: dict[str, Any],
    piece: dict[str, Any],
    result: TransferResult,
    target: Rig,
    part_regions: dict[str, list[str]],
    version: str,
    face_regions: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, Any]:
    """One transfer's settings and counts, the share of its Gaussians bound to the target's regions for its parts
    (``landing_fraction``: the zones) and, given ``face_regions`` (the source's and the target's region per face), the
    share that lands in the same region as on the source (``same_region_fraction``: a beard over the cheeks on the
    source lands on the target's cheeks).

    ``target`` is the target's rig with its (rig or landmark) regions; without regions for the parts the
    check says so in ``landing_note`` instead of a fraction.
    """
    names = set(piece["names"])
    expected = sorted({r for n in names for r in part_regions.get(n, []) if r in target.regions})
    binding = piece["gaussians"][gt.BINDING].to_numpy()
    check = {
        "source": transfer["source"],
        "target": transfer["target"],
        "segments": piece["segments"],
        "names": sorted(names),
        "strategy": transfer["strategy"],
        "transferred": len(result.transferred),
        "removed": int(result.changes["removed"].sum()),
        "dimmed": int(result.changes["dimmed"].sum()),
        "expected_regions": expected,
        "landing_fraction": landing_fraction(binding, target, expected) if expected else None,
        "same_region_fraction": same_region_fraction(binding, *face_regions) if face_regions is not None else None,
        "hair_transplant": bool(transfer["hair_transplant"]),
        "n": int(transfer["n"]),
        "o": float(transfer["o"]),
        "version": version,
    }
    if not expected:
        check["landing_note"] = (
            f"no landing check: the target has no regions for {sorted(names)} (it has {sorted(target.regions) or 'none'})"
        )
    return check


def describe_check(check: dict[str, Any]) -> str:
    """The check in one log line: counts, and where the Gaussians landed."""
    expected = check["expected_regions"]
    landing = f"{100 * check['landing_fraction']:.1f}% land in {expected}" if expected else check["landing_note"]
    if check.get("same_region_fraction") is not None:
        landing += f", {100 * check['same_region_fraction']:.1f}% in the region they sat in on the source"
    return f"{check['transferred']} Gaussians in, {check['removed']} removed, {check['dimmed']} dimmed; {landing}"
