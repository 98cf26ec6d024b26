"""ARKit clip JSON: a written clip reads back as written; a bad one's error names the file, the field and what was expected."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.arkit_clip import ArkitClip, parse_clip, write_clip
from tests.lam.conftest import clip_json


def test_a_written_clip_reads_back_as_written():
    rng = np.random.default_rng(0)
    clip = ArkitClip(["jawOpen", "eyeBlinkLeft"], rng.uniform(0, 1, (5, 2)).astype(np.float32), "c.json")
    back = parse_clip(write_clip(clip), "c.json")
    assert back.names == clip.names and back.source == "c.json"
    np.testing.assert_array_equal(back.weights, clip.weights)


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        (b"{not json", r"clip\.json, field 'json': expected a JSON document"),
        (b"[1, 2]", r"expected a JSON object with 'names' and 'frames', found list"),
        (b'{"frames": [{"weights": [0.1]}]}', r"field 'names': expected a non-empty list"),
        (b'{"names": ["jawOpen", "jawOpen"], "frames": [{"weights": [0, 0]}]}', r"field 'names': expected unique names.*jawOpen"),
        (b'{"names": ["jawOpen"], "frames": []}', r"field 'frames': expected a non-empty list"),
        (b'{"names": ["jawOpen"]}', r"field 'frames'"),
        (
            clip_json(["jawOpen", "eyeBlinkLeft"], [[0.1, 0.2], [0.3]]),
            r"field 'frames\[1\]\.weights': expected 2 numbers .*found 1 values",
        ),
        (b'{"names": ["jawOpen"], "frames": [{"weights": ["a"]}]}', r"frames\[0\]\.weights': expected numbers"),
        (
            b'{"names": ["jawOpen"], "frames": [{"weights": [0.1]}, {"weights": [NaN]}]}',
            r"frames\[1\]\.weights': expected finite",
        ),
        (b'{"names": ["jawOpen"], "frames": [{"time": 0}]}', r"frames\[0\]\.weights'"),
    ],
)
def test_clip_errors(data: bytes, pattern: str) -> None:
    with pytest.raises(AvatarInputError, match=pattern):
        parse_clip(data, "clip.json")
