"""ARKit blendshape clip JSON <-> :class:`ArkitClip`: the expressions that drive a LAM rig.

A clip file is JSON with ``names`` (ARKit coefficient names) and ``frames[i].weights`` (one weight per
name, usually in [0, 1]; weights outside are clipped on read); LAM's own ``arkit_clip.json`` is one.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceparts_pipeline.errors import AvatarInputError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ArkitClip:
    """Blendshape weights over time: ``weights[i, j]`` is coefficient ``names[j]`` in frame ``i``."""

    names: list[str]
    weights: np.ndarray  # (N, len(names)) float32
    source: str = "<in-memory>"


def parse_clip(data: bytes | str, source: str | Path) -> ArkitClip:
    """Parse and validate an ARKit clip JSON; errors name the file, the field and what was expected."""
    source = str(source)
    try:
        document = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise AvatarInputError(source, "json", f"expected a JSON document with 'names' and 'frames' ({exc})") from exc
    if not isinstance(document, dict):
        raise AvatarInputError(source, None, f"expected a JSON object with 'names' and 'frames', found {type(document).__name__}")
    names = document.get("names")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names):
        raise AvatarInputError(source, "names", f"expected a non-empty list of ARKit coefficient names, found {names!r:.120}")
    if len(set(names)) != len(names):
        repeated = sorted({n for n in names if names.count(n) > 1})
        raise AvatarInputError(source, "names", f"expected unique names, found repeated {repeated}")
    frames = document.get("frames")
    if not isinstance(frames, list) or not frames:
        raise AvatarInputError(source, "frames", "expected a non-empty list of frames, each with 'weights'")
    rows = []
    for i, frame in enumerate(frames):
        weights = frame.get("weights") if isinstance(frame, dict) else None
        if not isinstance(weights, list) or len(weights) != len(names):
            found = f"{len(weights)} values" if isinstance(weights, list) else repr(weights)[:60]
            raise AvatarInputError(source, f"frames[{i}].weights", f"expected {len(names)} numbers (one per name), found {found}")
        if not all(isinstance(w, int | float) and not isinstance(w, bool) for w in weights):
            raise AvatarInputError(source, f"frames[{i}].weights", "expected numbers")
        rows.append(weights)
    values = np.asarray(rows, dtype=np.float64)
    bad = ~np.isfinite(values)
    if bad.any():
        first = int(np.argwhere(bad)[0][0])
        raise AvatarInputError(source, f"frames[{first}].weights", "expected finite numbers, found NaN/inf")
    outside = (values < 0) | (values > 1)
    if outside.any():
        log.info(
            "%s: %d weights outside [0, 1] clipped (range %.3g..%.3g)", source, int(outside.sum()), values.min(), values.max()
        )
    return ArkitClip(list(names), np.clip(values, 0.0, 1.0).astype(np.float32), source)


def write_clip(clip: ArkitClip, fps: float = 30.0) -> bytes:
    """A clip as JSON bytes in the same layout (``names``, ``frames[i].weights`` and ``time``), read back as written."""
    frames = [{"weights": [float(w) for w in row], "time": i / fps} for i, row in enumerate(np.asarray(clip.weights))]
    return json.dumps({"names": list(clip.names), "frames": frames}).encode()
