"""Segment sheet colours: every named part its own colour and legend entry, all skin one tone."""

from __future__ import annotations

import pandas as pd

from faceparts_pipeline.pipelines.segment.nodes import SKIN_COLOUR, segment_colours


def test_parts_get_distinct_colours_and_skin_one_tone():
    names = ["skin"] * 17 + ["hair", "left_eye", "right_eye", "segment", "left_eyebrow", "right_eyebrow", "lips"]
    segments = pd.DataFrame({"segment_id": [f"c0_s{i}" for i in range(len(names))], "name": names})
    colour_of, legend = segment_colours(segments)
    assert set(colour_of) == set(segments["segment_id"])
    parts = [colour_of[i] for i, n in zip(segments["segment_id"], names, strict=True) if n != "skin"]
    assert len(set(parts)) == len(parts) and SKIN_COLOUR not in parts
    assert {colour_of[f"c0_s{i}"] for i in range(17)} == {SKIN_COLOUR}
    # every part in the legend (the lips too, though 23 segments come before it), unnamed ones after the parts
    assert list(legend)[:6] == [
        "c0_s17 hair",
        "c0_s18 left_eye",
        "c0_s19 right_eye",
        "c0_s21 left_eyebrow",
        "c0_s22 right_eyebrow",
        "c0_s23 lips",
    ]
    assert list(legend)[6:] == ["c0_s20 segment", "skin (17 segments)"]
