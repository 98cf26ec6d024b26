"""Splitting segments where they straddle face regions, and naming segments from regions."""

from __future__ import annotations

import numpy as np

from faceparts_pipeline.segment.catalog import UNNAMED, semantic_name
from faceparts_pipeline.segment.cluster import NOISE
from faceparts_pipeline.segment.region_split import SplitSettings, looks_like_strands, skin_channel, split_by_regions

STRANDS = {"hair", "left_eyebrow", "right_eyebrow", "beard", "mustache"}
SETTINGS = SplitSettings(min_fraction=0.02, min_size=5)


def _case():
    # channel 0: skin (forehead, cheeks, beard zone of a beardless face, lips); channel 1: hair running into a brow
    parts = np.array(
        ["skin"] * 60 + ["beard"] * 20 + ["lips"] * 10 + ["hair"] * 50 + ["left_eyebrow"] * 8 + [""] * 2, dtype=object
    )
    channels = np.array([0] * 90 + [1] * 60)
    clusters = np.array([0] * 90 + [0] * 58 + [NOISE] * 2)
    elongation = np.ones(len(parts))  # real captures: nothing is elongated
    return channels, clusters, parts, elongation


def test_a_brow_joined_to_the_hairline_and_the_lips_in_the_skin_are_split_off():
    channels, clusters, parts, elongation = _case()
    out = split_by_regions(channels, clusters, parts, elongation, STRANDS, 2.0, SETTINGS)
    brow, hair, lips = out[parts == "left_eyebrow"], out[parts == "hair"], out[parts == "lips"]
    assert len(set(brow)) == 1 and set(brow).isdisjoint(hair)  # the brow is a segment of its own
    assert len(set(hair)) == 1 and hair[0] == 0  # the hair keeps its id
    assert len(set(lips)) == 1 and lips[0] != 0 and (out[parts == "skin"] == 0).all()
    # the beard zone of a beardless face is skin: same channel as the skin, not elongated -> not split off
    assert (out[parts == "beard"] == 0).all()
    assert (out[clusters == NOISE] == NOISE).all()  # dropped noise stays dropped


def test_strands_in_the_skin_channel_are_split_off_when_elongated():
    channels, clusters, parts, elongation = _case()
    elongation[parts == "beard"] = 4.0  # a procedural beard: long thin splats
    out = split_by_regions(channels, clusters, parts, elongation, STRANDS, 2.0, SETTINGS)
    beard = out[parts == "beard"]
    assert len(set(beard)) == 1 and beard[0] not in (0, NOISE)


def test_small_pieces_and_whole_segments_are_left_alone():
    channels, clusters, parts, elongation = _case()
    out = split_by_regions(channels, clusters, parts, elongation, STRANDS, 2.0, SplitSettings(min_fraction=0.2, min_size=5))
    assert (out[parts == "left_eyebrow"] == 0).all()  # 8 of 58: below a fifth
    only_brow = split_by_regions(
        np.zeros(8, int), np.zeros(8, int), np.array(["left_eyebrow"] * 8, object), np.ones(8), STRANDS, 2.0, SETTINGS
    )
    assert (only_brow == 0).all()  # already the whole segment


def test_skin_channel_and_strand_rule():
    channels, _, parts, _ = _case()
    assert skin_channel(channels, parts) == 0
    assert skin_channel(channels, np.full(len(parts), "", object)) is None
    assert looks_like_strands(1, np.ones(5), 0, 2.0) and not looks_like_strands(0, np.ones(5), 0, 2.0)
    assert looks_like_strands(0, np.full(5, 3.0), 0, 2.0)


def test_names_come_from_regions_and_an_unexplained_segment_is_never_skin():
    names = {"scalp": "hair", "forehead": "skin", "left_brow": "left_eyebrow"}
    assert semantic_name({"scalp": 0.6, "forehead": 0.4}, False, names, STRANDS) == "skin"  # skin under the hair
    assert semantic_name({"scalp": 0.6, "forehead": 0.4}, True, names, STRANDS) == "hair"
    assert semantic_name({"left_brow": 1.0}, False, names, STRANDS) == UNNAMED
    assert semantic_name({"unassigned": 1.0}, True, names, STRANDS) == UNNAMED
    assert semantic_name({}, True, names, STRANDS) == UNNAMED == "segment"
