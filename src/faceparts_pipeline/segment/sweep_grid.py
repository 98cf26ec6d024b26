"""The clustering cells of a sweep: named clustering variants, each expanded over its eps / min_samples lists.

A variant is a set of ``segment.dbscan`` overrides plus ``split`` (the region split on or off), e.g.
``paper: {method: dbscan, eps: [0.005, 0.01], min_samples: [50, 100], noise: drop, split: false}``.
Without ``sweep.variants`` the sweep has one variant, ``segment``: the segment pipeline's own settings
over ``sweep.eps`` and ``sweep.min_samples`` (the sweep of the paper's Figure: k x eps).
"""

from __future__ import annotations

import copy
import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

SOURCE = "parameters 'sweep.variants'"


@dataclass(frozen=True)
class ClusteringCell:
    """One clustering of a sweep: its variant's name and the segment block it clusters with."""

    variant: str
    segment: dict[str, Any]  # the segment parameters with this cell's dbscan / split settings

    @property
    def eps(self) -> str:
        return str(self.segment["dbscan"].get("eps", "auto"))

    @property
    def min_samples(self) -> int:
        return int(self.segment["dbscan"]["min_samples"])

    @property
    def split(self) -> bool:
        return bool((self.segment.get("split") or {}).get("enabled", False))


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def clustering_cells(segment: Mapping[str, Any], sweep: Mapping[str, Any]) -> list[ClusteringCell]:
    """Every (variant, eps, min_samples) the sweep clusters with, in the order of the parameters."""
    variants = sweep.get("variants") or {"segment": {}}
    if not isinstance(variants, Mapping) or not all(isinstance(v, Mapping) for v in variants.values()):
        raise ValueError(f"{SOURCE}: expected {{name: {{method: ..., eps: ..., split: ...}}}}, found {variants!r}")
    cells = []
    for name, given in variants.items():
        overrides = dict(given)
        split = overrides.pop("split", None)
        if split is not None and not isinstance(split, bool):
            raise ValueError(f"{SOURCE}.{name}.split: expected true or false, found {split!r}")
        dbscan = {**segment["dbscan"], **{k: v for k, v in overrides.items() if k not in ("eps", "min_samples")}}
        own_grid = not sweep.get("variants") or dbscan.get("method") == "dbscan"
        default_eps = sweep.get("eps", [dbscan.get("eps", "auto")]) if own_grid else dbscan.get("eps", "auto")
        eps_values = _as_list(overrides.get("eps", default_eps))
        samples = _as_list(overrides.get("min_samples", sweep.get("min_samples", dbscan["min_samples"])))
        for eps, min_samples in itertools.product(eps_values, samples):
            block = copy.deepcopy(dict(segment))
            block["dbscan"] = {**dbscan, "eps": eps, "min_samples": int(min_samples)}
            if split is not None:
                block["split"] = {**(block.get("split") or {}), "enabled": split}
            cells.append(ClusteringCell(str(name), block))
    return cells
