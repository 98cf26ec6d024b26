"""ARKit blendshape clips for LAM rigs, and the gentle head turn that shows every timestep from a new angle.

A clip (:mod:`~faceparts_pipeline.formats.arkit_clip`) is sampled to the rig's timesteps; timestep 0 is
always neutral (all weights zero, no head turn). Without a clip the project makes its own (blinks, jaw open, smile, brow raise).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.arkit_clip import ArkitClip, parse_clip

log = logging.getLogger(__name__)
MAX_YAW_DEG, MAX_PITCH_DEG = 15.0, 5.0


def read_clip(path: str | Path) -> ArkitClip:
    """Read an ARKit clip JSON file."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise AvatarInputError(str(path), None, f"expected a readable ARKit clip JSON file ({exc.strerror or exc})") from exc
    return parse_clip(data, path)


def _check_timesteps(timesteps: int) -> int:
    if isinstance(timesteps, bool) or not isinstance(timesteps, int | np.integer) or timesteps < 1:
        raise AvatarInputError(None, "lam_timesteps", f"expected a whole number of timesteps >= 1, found {timesteps!r}")
    return int(timesteps)


def clip_weights(clip: ArkitClip, target_names: list[str], timesteps: int) -> np.ndarray:
    """Morph-target weights ``(timesteps, M)``: row 0 neutral, the rest frames spread evenly over the clip."""
    timesteps = _check_timesteps(timesteps)
    known = {n: j for j, n in enumerate(clip.names)}
    used = [n for n in target_names if n in known]
    if not used:
        raise AvatarInputError(
            clip.source, "names", f"expected some of the mesh's morph targets ({', '.join(target_names[:6])}, ...), found none"
        )
    ignored = [n for n in clip.names if n not in set(target_names)]
    if ignored:
        log.info("%s: the mesh has no morph target for %s; ignored", clip.source, ", ".join(ignored))
    frames = np.linspace(0, len(clip.weights) - 1, timesteps - 1).round().astype(int) if timesteps > 1 else np.zeros(0, int)
    out = np.zeros((timesteps, len(target_names)), dtype=np.float32)
    for m, name in enumerate(target_names):
        if name in known:
            out[1:, m] = clip.weights[frames, known[name]]
    return out


# the project's own clip: (ARKit names, weight, centre, half-width) of each event, over the sequence's phase 0..1
_OWN_EVENTS = [
    (("eyeBlinkLeft", "eyeBlinkRight"), 1.0, 0.12, 0.07),
    (("jawOpen",), 0.7, 0.30, 0.12),
    (("mouthSmileLeft", "mouthSmileRight", "cheekSquintLeft", "cheekSquintRight"), 0.8, 0.52, 0.12),
    (("eyeBlinkLeft", "eyeBlinkRight"), 1.0, 0.62, 0.06),
    (("browInnerUp", "browOuterUpLeft", "browOuterUpRight", "eyeWideLeft", "eyeWideRight"), 0.9, 0.78, 0.12),
    (("jawOpen", "mouthFunnel"), 0.5, 0.93, 0.08),
]


def own_clip_weights(target_names: list[str], timesteps: int) -> np.ndarray:
    """The project's own expression sequence ``(timesteps, M)``: blinks, jaw open, smile, brow raise; row 0 neutral."""
    timesteps = _check_timesteps(timesteps)
    phase = np.arange(timesteps) / max(timesteps - 1, 1)
    index = {n: m for m, n in enumerate(target_names)}
    out = np.zeros((timesteps, len(target_names)), dtype=np.float64)
    for names, weight, centre, half_width in _OWN_EVENTS:
        bump = weight * 0.5 * (1 + np.cos(np.pi * np.clip((phase - centre) / half_width, -1, 1)))  # raised cosine
        for name in names:
            if name in index:
                out[:, index[name]] = np.maximum(out[:, index[name]], bump)
    if not any(n in index for names, *_ in _OWN_EVENTS for n in names):
        log.warning("the mesh has none of the ARKit morph targets the project's own clip uses; the face stays neutral")
    out[0] = 0.0
    return out.astype(np.float32)


def head_turn(timesteps: int) -> np.ndarray:
    """Rotations ``(timesteps, 3, 3)`` of a gentle head turn: yaw up to +-15 deg, pitch up to 5 deg, none at timestep 0."""
    timesteps = _check_timesteps(timesteps)
    phase = np.arange(timesteps) / max(timesteps - 1, 1)
    yaw = MAX_YAW_DEG * np.sin(2 * np.pi * phase)  # right, back, left, back
    pitch = MAX_PITCH_DEG * 0.5 * (1 - np.cos(2 * np.pi * phase))  # a slight nod, deepest mid-sequence
    turn = Rotation.from_euler("YX", np.stack([yaw, pitch], axis=1), degrees=True).as_matrix()
    turn[0] = np.eye(3)
    return turn


def turn_pivot(positions: np.ndarray) -> np.ndarray:
    """A point near the top of the neck, about which the head turns: centred in x and z, 30% up the mesh."""
    low, high = positions.min(axis=0).astype(np.float64), positions.max(axis=0).astype(np.float64)
    centre = (low + high) / 2
    return np.array([centre[0], low[1] + 0.3 * (high[1] - low[1]), centre[2]])
