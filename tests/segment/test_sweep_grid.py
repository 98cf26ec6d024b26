"""The sweep's clustering cells: variants expanded over their eps / min_samples lists."""

from __future__ import annotations

import pytest

from faceparts_pipeline.segment.settings import segment_settings
from faceparts_pipeline.segment.sweep_grid import clustering_cells, sweep_settings

SEGMENT = segment_settings(
    {
        "dbscan": {"method": "surface", "eps": "auto", "min_samples": 10, "noise": "attach"},
        "split": {"enabled": True, "parts": ["lips"]},
        "training": {"epochs": 3},
    }
)


def test_without_variants_the_segment_settings_run_over_the_sweep_eps_grid():
    cells = clustering_cells(SEGMENT, sweep_settings({"eps": ["auto", 0.004], "min_samples": 7, "variants": None}))
    grid = [(c.variant, c.eps, c.min_samples, c.split) for c in cells]
    assert grid == [("segment", "auto", 7, True), ("segment", "0.004", 7, True)]
    assert all(c.segment.dbscan.method == "surface" and c.segment.training.epochs == 3 for c in cells)


def test_variants_expand_their_own_lists_and_only_dbscan_takes_the_sweep_eps():
    sweep = {
        "eps": ["knee", 0.01],
        "min_samples": [50, 100],
        "variants": {
            "paper": {"method": "dbscan", "noise": "drop", "whole_pieces": False, "split": False},
            "hdbscan": {"method": "hdbscan", "min_samples": 20, "split": False},
            "surface_split": {},
        },
    }
    cells = clustering_cells(SEGMENT, sweep_settings(sweep))
    grid = [(c.variant, c.eps, c.min_samples, c.split, c.segment.dbscan.method) for c in cells]
    assert grid == [
        ("paper", "knee", 50, False, "dbscan"),
        ("paper", "knee", 100, False, "dbscan"),
        ("paper", "0.01", 50, False, "dbscan"),
        ("paper", "0.01", 100, False, "dbscan"),
        ("hdbscan", "auto", 20, False, "hdbscan"),
        ("surface_split", "auto", 50, True, "surface"),
        ("surface_split", "auto", 100, True, "surface"),
    ]
    assert cells[0].segment.dbscan.noise == "drop" and cells[-1].segment.dbscan.noise == "attach"
    assert SEGMENT.split.enabled is True  # the caller's settings are not changed


@pytest.mark.parametrize(
    "variants", [["paper"], {"paper": 3}, {"paper": {"split": "yes"}}, {"paper": {"method": "kmeans"}}, {"paper": {"eps": [-1]}}]
)
def test_malformed_variants_name_the_parameter(variants):
    with pytest.raises(ValueError, match=r"parameters_sweep.yml: sweep.variants(.paper)?\b"):
        clustering_cells(SEGMENT, sweep_settings({"variants": variants}))
