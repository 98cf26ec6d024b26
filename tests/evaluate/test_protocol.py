"""The evaluation protocol: profiles, overrides and which pairs get rendered."""

from __future__ import annotations

import pandas as pd
import pytest

from faceparts_pipeline.evaluate.protocol import CONTROL, REFERENCE, TRANSFER, plan_pairs, resolve_settings


def _segments(*names: str) -> pd.DataFrame:
    return pd.DataFrame({"segment_id": [f"c0_s{i}" for i in range(len(names))], "name": list(names)})


def test_profiles_and_overrides():
    quick, paper = resolve_settings({}), resolve_settings({"profile": "paper"})
    assert (quick.protocol.timesteps, paper.protocol.timesteps) == (3, 20) and len(paper.protocol.views) == 3
    given = resolve_settings({"profile": "paper", "timesteps": 5, "image_size": None})
    assert (given.protocol.timesteps, given.protocol.image_size) == (5, 512)  # null: the profile's
    assert resolve_settings({"identity_model": {"arcface_onnx": "/x.onnx"}}).identity_model.min_face_size == 32
    with pytest.raises(ValueError, match="parameters_evaluate.yml: evaluate.profile: expected one of 'quick', 'paper'"):
        resolve_settings({"profile": "fast"})
    with pytest.raises(ValueError, match="evaluate.timesteps: expected null or an integer >= 1, got 0"):
        resolve_settings({"timesteps": 0})


def test_each_class_segment_goes_to_every_other_avatar_with_control_and_reference_pairs():
    segments = {
        "a": _segments("beard", "left_eyebrow", "right_eyebrow", "skin"),
        "b": _segments("skin", "hair"),
        "c": _segments("beard", "skin"),
    }
    settings = resolve_settings({"profile": "paper"})
    plan = plan_pairs(["a", "b", "c"], segments, settings)
    transfers = [p for p in plan if p["kind"] == TRANSFER]
    assert sorted(p["name"] for p in transfers) == sorted(
        ["a__beard__b", "a__beard__c", "c__beard__a", "c__beard__b", "a__eyebrows__b", "a__eyebrows__c"]
    )
    assert next(p for p in transfers if p["class"] == "eyebrows")["segments"] == ["c0_s1", "c0_s2"]  # both brows together
    assert sum(p["kind"] == CONTROL for p in plan) == 3 and sum(p["kind"] == REFERENCE for p in plan) == 3
    quick = plan_pairs(["a", "b", "c"], segments, resolve_settings({"sources_per_class": 1}))
    assert {p["source"] for p in quick if p["class"] == "beard"} == {"a"}
    with pytest.raises(ValueError, match="none of the avatars"):
        plan_pairs(["b", "c"], {"b": _segments("skin"), "c": _segments("skin")}, settings)
    with pytest.raises(ValueError, match="at least two avatars"):
        plan_pairs(["a"], segments, settings)
