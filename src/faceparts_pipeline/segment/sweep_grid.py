"""The clustering cells of a sweep: named clustering variants, each expanded over its eps / min_samples lists.

A variant is a set of ``segment.dbscan`` overrides plus ``split`` (the region split on or off), e.g.
``paper: {method: dbscan, eps: [0.005, 0.01], min_samples: [50, 100], noise: drop, split: false}``.
Without ``sweep.variants`` the sweep has one variant, ``segment``: the segment pipeline's own settings
over ``sweep.eps`` and ``sweep.min_samples`` (the sweep of the paper's Figure: k x eps).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any, Literal

from faceparts_pipeline.parameters import SettingsError, from_mapping, parse_fields, run_list, setting, validate
from faceparts_pipeline.segment.cluster import ClusteringSettings
from faceparts_pipeline.segment.settings import SegmentSettings

PARAMS_FILE = "parameters_sweep.yml"


@dataclass(frozen=True)
class SweepSettings:
    """The ``sweep`` block: avatars, bottleneck sizes and the clustering cells run on each model."""

    avatars: tuple[str, ...] | None = run_list(None)  # read when the pipelines are built; None: the configured avatars
    k: tuple[int, ...] = setting((3, 4, 5, 6, 7), ge=1)
    eps: tuple[Literal["auto", "knee"] | float, ...] = setting(("auto",), gt=0)  # of DBSCAN variants that name none
    min_samples: int | tuple[int, ...] = setting(10, ge=1)  # or a list; a variant's own value wins
    # name -> segment.dbscan overrides plus `split`; list values are swept. None: the segment settings as they are
    variants: dict[str, dict[str, Any]] | None = run_list(None)
    training: dict[str, Any] = setting({"epochs": 20})  # merged over segment.training


def sweep_settings(params: Mapping[str, Any] | None) -> SweepSettings:
    """The ``sweep`` block as :class:`SweepSettings`."""
    return from_mapping(SweepSettings, params, PARAMS_FILE, "sweep")


@dataclass(frozen=True)
class ClusteringCell:
    """One clustering of a sweep: its variant's name and the segment settings it clusters with."""

    variant: str
    segment: SegmentSettings  # the segment settings with this cell's dbscan / split settings

    @property
    def eps(self) -> str:
        return str(self.segment.dbscan.eps)

    @property
    def min_samples(self) -> int:
        return self.segment.dbscan.min_samples

    @property
    def split(self) -> bool:
        return self.segment.split.enabled


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value]


def _one(name: str, value: Any, key: str) -> Any:
    """One swept value of a ``segment.dbscan`` field, checked."""
    return parse_fields(ClusteringSettings, {name: value}, PARAMS_FILE, key)[name]


def clustering_cells(segment: SegmentSettings, sweep: SweepSettings) -> list[ClusteringCell]:
    """Every (variant, eps, min_samples) the sweep clusters with, in the order of the parameters."""
    variants = sweep.variants or {"segment": {}}
    cells = []
    for name, given in variants.items():
        key = f"sweep.variants.{name}"
        if not isinstance(given, Mapping):
            raise SettingsError(PARAMS_FILE, key, "a mapping of segment.dbscan overrides and split", given)
        overrides = dict(given)
        split = overrides.pop("split", None)
        if split is not None and not isinstance(split, bool):
            raise SettingsError(PARAMS_FILE, f"{key}.split", "true or false", split)
        lists = {k: overrides.pop(k) for k in ("eps", "min_samples") if k in overrides}
        dbscan = replace(segment.dbscan, **parse_fields(ClusteringSettings, overrides, PARAMS_FILE, key))
        own_grid = not sweep.variants or dbscan.method == "dbscan"
        default_eps = sweep.eps if own_grid else dbscan.eps
        eps_values = [_one("eps", e, f"{key}.eps") for e in _as_list(lists.get("eps", default_eps))]
        samples = [_one("min_samples", m, f"{key}.min_samples") for m in _as_list(lists.get("min_samples", sweep.min_samples))]
        for eps, min_samples in itertools.product(eps_values, samples):
            cell = validate(replace(dbscan, eps=eps, min_samples=min_samples), PARAMS_FILE, key)
            split_settings = segment.split if split is None else replace(segment.split, enabled=split)
            cells.append(ClusteringCell(str(name), replace(segment, dbscan=cell, split=split_settings)))
    return cells
