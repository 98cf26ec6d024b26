"""Splitting segments where they straddle face regions, and naming segments from regions."""

from __future__ import annotations

import re

import numpy as np
import pytest

from faceparts_pipeline.parameters import from_mapping
from faceparts_pipeline.render import Camera
from faceparts_pipeline.render.visibility import AvatarViews
from faceparts_pipeline.segment.catalog import UNNAMED, semantic_name
from faceparts_pipeline.segment.cluster import NOISE
from faceparts_pipeline.segment.grouping import group_segments, seen_opacity
from faceparts_pipeline.segment.region_split import (
    FillIn,
    HairRule,
    SplitSettings,
    fill_by_footprint,
    hair_by_regions,
    looks_like_strands,
    skin_channel,
    split_parts,
)
from faceparts_pipeline.segment.settings import segment_settings
from tests.render.test_renderer import _splats

STRANDS = {"hair", "left_eyebrow", "right_eyebrow", "beard", "mustache"}
PLAIN = {"strand_darker": 0.2, "strand_min_opacity": 0.0}  # the colour bar these cases are drawn for, no opacity bar
SETTINGS = SplitSettings(min_size=5, **PLAIN)


def _split_block(block: dict) -> SplitSettings:
    return from_mapping(SplitSettings, block, "parameters_segment.yml", "segment.split")


def _case():
    # channel 0: skin (forehead, cheeks, the beard zone of a beardless face, lips); channel 1: hair running into a brow;
    # channel 2: an eye's lashes, the rest of the eye (its iris) being in channel 1
    parts = np.array(
        ["skin"] * 60
        + ["beard"] * 20
        + ["lips"] * 10
        + ["hair"] * 50
        + ["left_eyebrow"] * 8
        + [""] * 2
        + ["left_eye"] * 12
        + ["left_eye"] * 6,
        dtype=object,
    )
    channels = np.array([0] * 90 + [1] * 60 + [1] * 12 + [2] * 6)
    clusters = np.array([0] * 90 + [0] * 58 + [NOISE] * 2 + [0] * 12 + [0] * 6)
    return channels, clusters, parts


def test_a_brow_joined_to_the_hairline_the_lips_in_the_skin_and_an_eye_over_two_channels_become_segments():
    channels, clusters, parts = _case()
    out_channels, out, _ = split_parts(channels, clusters, parts, STRANDS, SETTINGS)
    key = np.char.add(out_channels.astype(str), np.char.add("_", out.astype(str)))
    brow, hair, lips, eye = key[parts == "left_eyebrow"], key[parts == "hair"], key[parts == "lips"], key[parts == "left_eye"]
    assert len(set(brow)) == 1 and set(brow).isdisjoint(hair)  # the brow is a segment of its own
    assert set(hair) == {"1_0"}  # the hair keeps its id
    assert len(set(lips)) == 1 and lips[0] != "0_0" and set(key[parts == "skin"]) == {"0_0"}
    assert len(set(eye)) == 1 and eye[0].startswith("1_")  # one eye, filed under the channel most of it is in
    # the beard zone of a beardless face is skin: it lies in the skin channel -> not split off
    assert set(key[parts == "beard"]) == {"0_0"}
    assert (out[clusters == NOISE] == NOISE).all()  # dropped noise stays dropped


def test_small_pieces_are_left_alone_and_no_regions_change_nothing():
    channels, clusters, parts = _case()
    _, out, _ = split_parts(channels, clusters, parts, STRANDS, SplitSettings(min_size=9, **PLAIN))
    assert (out[parts == "left_eyebrow"] == 0).all()  # 8 Gaussians: too few for a segment
    same_channels, same, _ = split_parts(channels, clusters, np.empty(0, object), STRANDS, SETTINGS)
    assert (same == clusters).all() and (same_channels == channels).all()


def test_skin_channel_and_strand_rule():
    channels, _, parts = _case()
    assert skin_channel(channels, parts) == 0
    assert skin_channel(channels, np.full(len(parts), "", object)) is None
    # skin under the hair counts for neither: a channel of scalp skin and beard zone is not the skin's
    under_hair = np.array(["hair"] * 50 + ["skin"] * 10 + ["beard"] * 40 + ["skin"] * 30, dtype=object)
    assert skin_channel(np.array([0] * 60 + [1] * 70), under_hair) == 0
    assert looks_like_strands(1, np.ones(5), 0, 2.0) and not looks_like_strands(0, np.ones(5), 0, 2.0)
    assert looks_like_strands(0, np.full(5, 3.0), 0, 2.0)


def test_names_come_from_regions_and_an_unexplained_segment_is_never_skin():
    names = {"scalp": "hair", "forehead": "skin", "left_brow": "left_eyebrow"}
    assert semantic_name({"scalp": 0.6, "forehead": 0.4}, False, names, STRANDS) == "skin"  # skin under the hair
    assert semantic_name({"scalp": 0.6, "forehead": 0.4}, True, names, STRANDS) == "hair"
    assert semantic_name({"left_brow": 1.0}, False, names, STRANDS) == UNNAMED
    assert semantic_name({"unassigned": 1.0}, True, names, STRANDS) == UNNAMED
    assert semantic_name({}, True, names, STRANDS) == UNNAMED == "segment"


def test_a_strand_part_keeps_only_hair_darker_than_the_skin():
    # a beardless chin whose skin fell in a non-skin channel (LAM nyx), beside a dark goatee in the same channel
    parts = np.array(["skin"] * 40 + ["beard"] * 30 + ["hair"] * 20, dtype=object)
    channels = np.array([0] * 40 + [1] * 30 + [1] * 20)
    clusters = np.zeros(len(parts), dtype=int)
    colours = np.full((len(parts), 3), 0.7)  # skin-coloured ...
    colours[40:52] = 0.2  # ... but for 12 dark goatee Gaussians
    colours[70:] = 0.25  # and the hair
    out_channels, out, _ = split_parts(channels, clusters, parts, STRANDS, SETTINGS, colours)
    key = np.char.add(out_channels.astype(str), np.char.add("_", out.astype(str)))
    goatee, chin = key[40:52], key[52:70]
    assert len(set(goatee)) == 1 and goatee[0] != "1_0"  # the dark hair is the beard segment
    assert set(chin) == {"1_0"}  # the skin-coloured chin stays where clustering put it
    no_rule = split_parts(
        channels, clusters, parts, STRANDS, SplitSettings(min_size=5, strand_darker=None, strand_min_opacity=0.0), colours
    )[1]
    assert len(set(no_rule[40:70])) == 1 and no_rule[40] != 0  # without the colour rule the whole chin is beard


def test_a_dark_brow_gaussian_filed_with_the_skin_stays_brow_when_its_look_is_known():
    # a brow of 14 dark Gaussians, 4 of which the network filed with the skin's channel (LAM p2-1: which 4 changes from
    # one training to the next), and a light, skin-coloured Gaussian of the brow zone in the brow's channel
    parts = np.array(["skin"] * 40 + ["left_eyebrow"] * 15, dtype=object)
    channels = np.array([0] * 40 + [1] * 10 + [0] * 4 + [1])
    clusters = np.zeros(len(parts), dtype=int)
    colours = np.full((len(parts), 3), 0.7)
    colours[40:54] = 0.2
    out_channels, out, named = split_parts(channels, clusters, parts, STRANDS, SETTINGS, colours)
    key = np.char.add(out_channels.astype(str), np.char.add("_", out.astype(str)))
    brow = f"{named['left_eyebrow'][0]}_{named['left_eyebrow'][1]}"
    assert set(key[40:54]) == {brow}  # all 14 dark ones, the 4 of the skin's channel too
    assert key[54] != brow  # the light one stays where clustering put it
    by_channel = split_parts(channels, clusters, parts, STRANDS, SETTINGS)[1]  # no colours: the channel decides
    assert (by_channel[50:54] == 0).all() and len(set(by_channel[40:50])) == 1 and by_channel[40] != 0


def test_a_strand_part_keeps_only_gaussians_opaque_enough_to_be_seen_as_hair():
    # a brow of 12 opaque dark Gaussians and 10 faint dark ones beside it (LAM's shading round a brow, ink hatching)
    parts = np.array(["skin"] * 40 + ["left_eyebrow"] * 22 + ["lips"] * 10, dtype=object)
    channels = np.array([0] * 40 + [1] * 22 + [1] * 10)
    clusters = np.zeros(len(parts), dtype=int)
    colours = np.full((len(parts), 3), 0.7)
    colours[40:62] = 0.2
    opacity = np.full(len(parts), 0.4)
    opacity[52:62] = 0.08  # the faint ones
    opacity[62:] = 0.05  # faint lips: not a strand part, kept whole
    settings = SplitSettings(min_size=5, strand_darker=0.2, strand_min_opacity=0.15)
    out_channels, out, _ = split_parts(channels, clusters, parts, STRANDS, settings, colours, opacity)
    key = np.char.add(out_channels.astype(str), np.char.add("_", out.astype(str)))
    brow, faint, lips = key[40:52], key[52:62], key[62:]
    assert len(set(brow)) == 1 and brow[0] != "1_0"  # the opaque hair is the brow segment
    assert set(faint) == {"1_0"}  # the faint Gaussians stay where clustering put them
    assert len(set(lips)) == 1 and lips[0] not in {"1_0", brow[0]}  # the rule is for strand parts only
    everything = split_parts(channels, clusters, parts, STRANDS, SETTINGS, colours, opacity)[1]
    assert len(set(everything[40:62])) == 1 and everything[40] != 0  # without it the faint ones join the brow


def test_the_hair_drops_face_lines_and_light_skin_and_takes_the_scalps_shown_highlights():
    # channel 0: skin (forehead, cheeks; scalp skin hidden under the hair; the hair's light highlights on the scalp)
    # channel 1: the hair segment, run from the hairline down a dark nose line and onto the neck
    regions = np.array(
        ["forehead"] * 30 + ["left_cheek"] * 20 + ["scalp"] * 10 + ["scalp"] * 10
        + ["scalp"] * 40 + ["nose"] * 10 + ["neck"] * 5 + ["neck"] * 5
    )  # fmt: skip
    channels = np.array([0] * 70 + [1] * 60)
    clusters = np.zeros(130, dtype=np.int32)
    grey = np.array([[0.8] * 3] * 50 + [[0.8] * 3] * 10 + [[0.9] * 3] * 10 + [[0.1] * 3] * 50 + [[0.7] * 3] * 5 + [[0.2] * 3] * 5)
    shown = np.array([0.9] * 50 + [0.1] * 10 + [0.95] * 10 + [0.8] * 60)
    settings = SplitSettings(hair=HairRule(enabled=True, min_shown=0.85, darker=0.4))
    out_channels, out = hair_by_regions(channels, clusters, regions, settings, shown, grey)
    key = np.char.add(out_channels.astype(str), np.char.add("_", out.astype(str)))
    hair = key == "1_0"
    assert hair[70:110].all() and hair[125:130].all()  # the scalp's hair and the dark hair on the neck stay
    assert not hair[110:125].any()  # the nose line and the light neck skin leave ...
    assert len(set(key[110:125])) == 1 and key[110] != "0_0"  # ... for one segment of their own
    assert hair[60:70].all() and not hair[50:60].any()  # shown highlights join, the hidden scalp skin does not
    assert set(key[:50]) == {"0_0"}
    # without views (no shown shares) nothing joins; without colours only the face lines leave
    _, no_views = hair_by_regions(channels, clusters, regions, settings, None, grey)
    assert (no_views[60:70] == 0).all() and (channels[60:70] == 0).all()
    out_channels, no_colours = hair_by_regions(channels, clusters, regions, settings, shown, None)
    stays = (out_channels == 1) & (no_colours == 0)
    assert stays[120:125].all() and not stays[110:120].any()


def test_hair_off_the_scalp_must_hang_from_it():
    # a strip of scalp, hair hanging from it down the neck, and apart from both a dark lip that clustering put with
    # the hair (a full beard hid the lips from the landmarks, so the lip lies in the plain skin region)
    xs = np.arange(40) * 1e-3
    scalp = np.stack([xs, np.full(40, 0.10), np.zeros(40)], axis=1)
    hanging = np.stack([np.full(20, 0.02), 0.10 - (np.arange(1, 21) * 1e-3), np.zeros(20)], axis=1)
    lip = np.stack([xs[:15] + 0.01, np.full(15, 0.03), np.zeros(15)], axis=1)
    skin = np.stack([xs, np.full(40, 0.06), np.zeros(40)], axis=1)
    positions = np.concatenate([scalp, hanging, lip, skin])
    regions = np.array(["scalp"] * 40 + ["neck"] * 20 + ["skin"] * 15 + ["forehead"] * 40)
    channels = np.array([1] * 75 + [0] * 40)
    clusters = np.zeros(len(regions), dtype=np.int32)
    colours = np.array([[0.1] * 3] * 75 + [[0.8] * 3] * 40)
    settings = SplitSettings(hair=HairRule(enabled=True, min_shown=0.85, darker=0.4))
    out_channels, out = hair_by_regions(channels, clusters, regions, settings, None, colours, positions=positions)
    hair = (out_channels == 1) & (out == 0)
    assert hair[:60].all() and not hair[60:75].any()  # the hanging hair stays, the lip leaves
    _, without = hair_by_regions(channels, clusters, regions, settings, None, colours)
    assert (without[:75] == 0).all()  # without positions the lip stays in the hair


@pytest.mark.parametrize(
    ("hair", "names"),
    [
        ({"enabled": True, "min_shown": 1.5}, "split.hair.min_shown"),
        ({"enabled": True, "darker": 1.0}, "split.hair.darker"),
        ({"enabled": True, "never_in": "nose"}, "split.hair.never_in"),
        ({"enabled": True, "shown": 0.8}, "segment.split.hair: expected keys among enabled, min_shown"),
    ],
)
def test_bad_hair_settings_name_the_parameter(hair, names):
    with pytest.raises(ValueError, match=re.escape(names)):
        _split_block({"hair": hair})
    assert _split_block({"hair": {"enabled": True, "darker": None}}).hair.darker is None


def test_strands_judged_as_seen_leave_the_half_hidden_shading_under_a_brow_and_keep_hidden_strands():
    """``split.strand_seen``: a round splat meets the strand opacity bar by opacity x the share a view shows, a strand
    splat by its own opacity (inner strands of a volumetric brow are hidden by outer ones), through group_segments."""
    rng = np.random.default_rng(0)
    world = np.concatenate([rng.normal(0, 0.002, (30, 3)), rng.normal([0.1, 0, 0], 0.002, (50, 3))])
    channels = np.array([0] * 30 + [1] * 50)  # skin; then a brow, the shading under it, hidden strands, in one channel
    regions = np.array(["forehead"] * 30 + ["left_brow"] * 50)
    colours = np.array([[0.8] * 3] * 30 + [[0.1] * 3] * 50)
    opacity = np.array([0.9] * 30 + [0.5] * 20 + [0.3] * 20 + [0.9] * 10)
    shown = np.array([1.0] * 30 + [0.9] * 20 + [0.3] * 20 + [0.05] * 10)  # the shading: 0.3 x 0.3 = 0.09 as seen
    elongation = np.array([1.2] * 70 + [8.0] * 10)  # the last ten: strands under the brow's outer ones
    segment = {
        "dbscan": {"method": "dbscan", "eps": 0.02, "min_samples": 3, "whole_pieces": False},
        "split": {
            "enabled": True,
            "parts": ["left_eyebrow"],
            "strand_min_opacity": 0.15,
            "strand_seen": True,
            **{rule: {"enabled": False} for rule in ("grow", "fill_in", "hair")},
        },
        "semantic": {
            "regions": {"forehead": "skin", "left_brow": "left_eyebrow"},
            "strand_parts": ["left_eyebrow"],
            "min_elongation": 2.0,
        },
    }
    args = {"colours": colours, "opacity": opacity, "shown": shown, "elongation": elongation}
    seen = group_segments(world, channels, segment_settings(segment), regions, **args)
    brow = seen.cluster[30:50]
    assert len(set(brow)) == 1 and set(seen.cluster[50:70]).isdisjoint(brow)  # the shading stays out of the brow
    assert set(seen.cluster[70:]) == set(brow)  # hidden strands are brow all the same
    assert not (seen_opacity(opacity, shown) >= 0.15)[70:].any()  # (they would not be, judged as seen)
    segment["split"]["strand_seen"] = False
    raw = group_segments(world, channels, segment_settings(segment), regions, **args)
    assert len(set(raw.cluster[30:])) == 1  # by raw opacity (0.3 >= 0.15) the shading is brow too
    segment["split"]["strand_seen"] = "yes"
    with pytest.raises(ValueError, match="segment.split.strand_seen: expected true or false, got 'yes'"):
        segment_settings(segment)


def _brow_scene():
    """A brow of five dark splats at 1 m before a camera (2 px a mm); beside it what a fill-in must judge."""
    means = [[x, 0, 1.0] for x in (-0.008, -0.004, 0.0, 0.004, 0.008)] + [
        [0.0, 0.0, 1.003],  # 5: an inner one behind the brow, showing only through it
        [0.002, 0.0, 0.999],  # 6: a light one on the brow
        [0.0, 0.005, 1.0],  # 7: shading 5 mm below it, drawn mostly beside it
        [0.0, 0.0, 0.95],  # 8: something 5 cm in front, within the brow's pixels but far from it
        [0.004, 0.0, 0.998],  # 9: a Gaussian of another part (an eye, say) on the brow
    ]
    scales = [[0.003, 0.0015, 0.0003]] * 5 + [[0.001] * 3, [0.0008] * 3, [0.004, 0.002, 0.0003], [0.0008] * 3, [0.0008] * 3]
    opacity = [0.8] * 5 + [0.9, 0.5, 0.4, 0.5, 0.5]
    rgb = [[0.1] * 3] * 6 + [[0.9] * 3, [0.4] * 3, [0.5] * 3, [0.5] * 3]
    camera = Camera(101, 101, 2000.0, 2000.0, 50.5, 50.5, np.eye(4))
    channels = np.array([1] * 5 + [0] * 4 + [2])
    clusters = np.array([3] * 5 + [0] * 4 + [5])
    named = {"left_eyebrow": (1, 3), "left_eye": (2, 5)}
    return np.asarray(means), AvatarViews(_splats(means, scales, opacity, rgb), (camera,)), channels, clusters, named


def test_the_fill_in_takes_what_shows_through_and_on_a_brow_and_leaves_what_shows_beside_it_or_is_far():
    means, views, channels, clusters, named = _brow_scene()
    settings = SplitSettings(fill_in=FillIn(parts=("left_eyebrow",), coverage=0.35, near=0.006))
    out_channels, out = fill_by_footprint(channels, clusters, named, means, views.coverage_votes, settings)
    brow = (out_channels == 1) & (out == 3)
    assert brow.tolist() == [True] * 7 + [False] * 3, "inner and light join; the shading, the far one and the eye stay"
    assert (out_channels[9], out[9]) == (2, 5)
    off = SplitSettings(fill_in=FillIn(enabled=False, coverage=0.35, near=0.006))
    same = fill_by_footprint(channels, clusters, named, means, views.coverage_votes, off)
    assert np.array_equal(same[1], clusters) and np.array_equal(same[0], channels)
    wide = SplitSettings(fill_in=FillIn(parts=("left_eyebrow",), coverage=0.35, near=0.1))
    assert fill_by_footprint(channels, clusters, named, means, views.coverage_votes, wide)[1][8] == 3, "near enough now"
    strands = np.array([8.0] * 5 + [1.0] * 5)  # a brow drawn with strands: what shows between them is skin
    kept = fill_by_footprint(channels, clusters, named, means, views.coverage_votes, settings, strands, 2.0)
    assert np.array_equal(kept[1], clusters)
    round_splats = np.ones(10)
    assert np.array_equal(
        fill_by_footprint(channels, clusters, named, means, views.coverage_votes, settings, round_splats)[1], out
    )


def test_split_parts_names_the_segment_each_part_became():
    channels, clusters, parts = _case()
    out_channels, out, named = split_parts(channels, clusters, parts, STRANDS, SETTINGS)
    assert set(named) <= set(SETTINGS.parts) and named
    for part, (c, k) in named.items():
        members = (out_channels == c) & (out == k)
        assert members.any() and set(parts[members]) == {part}


@pytest.mark.parametrize(
    ("fill", "names"),
    [
        ({"enabled": "yes"}, "split.fill_in.enabled"),
        ({"enabled": True, "parts": "left_eyebrow"}, "split.fill_in.parts"),
        ({"enabled": True, "coverage": 1.5}, "split.fill_in.coverage"),
        ({"enabled": True, "near": 0}, "split.fill_in.near"),
        ({"enabled": True, "radius": 1}, "split.fill_in"),
    ],
)
def test_bad_fill_in_settings_name_the_parameter(fill, names):
    with pytest.raises(ValueError, match=re.escape(names)):
        _split_block({"fill_in": fill})
