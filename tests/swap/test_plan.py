"""Which transfers a swap run does, from conf or from the command line."""

from __future__ import annotations

import pytest

from faceparts_pipeline.swap.plan import SwapSettings, plan_transfers


def test_command_line_transfer_wins_and_gets_defaults():
    # --params "swap.source=a,swap.segments=[beard],swap.target=b" replaces the whole swap mapping
    plan = plan_transfers({"source": "a", "segments": ["beard"], "target": "b"})
    assert len(plan) == 1
    assert plan[0]["name"] == "a__beard__b" and plan[0]["strategy"] == SwapSettings.strategy and plan[0]["n"] == SwapSettings.n


def test_list_of_transfers_with_overrides():
    params = {
        "strategy": "overlap",
        "o": 0.5,
        "transfers": [
            {"source": "a", "segments": "mustache", "target": "b"},
            {"source": "c", "segments": ["left_eyebrow", "right_eyebrow"], "target": "b", "strategy": "replacement", "n": 4},
        ],
    }
    first, second = plan_transfers(params)
    assert first["segments"] == ["mustache"] and first["strategy"] == "overlap" and first["o"] == 0.5
    assert second["name"] == "c__left_eyebrow+right_eyebrow__b" and second["strategy"] == "replacement" and second["n"] == 4


@pytest.mark.parametrize(
    "params,message",
    [
        ({}, "parameters_swap.yml: swap.transfers: expected at least one transfer"),
        ({"transfers": [{"source": "a", "target": "b"}]}, r"parameters_swap.yml: swap.transfers\[0\].segments: expected a value"),
        ({"source": "a", "segments": ["beard"], "target": "a"}, "swap.target: expected an avatar other than the source, got 'a'"),
        ({"strategy": "swap", "transfers": []}, "swap.strategy: expected one of 'replacement', 'overlap', got 'swap'"),
    ],
)
def test_bad_plans_are_refused(params, message):
    with pytest.raises(ValueError, match=message):
        plan_transfers(params)
