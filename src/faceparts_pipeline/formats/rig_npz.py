"""``rig.npz``, the project's rig file: a :class:`~faceparts_pipeline.rig.Rig` <-> compressed ``.npz`` bytes.

It holds ``faces (F,3)``, ``vertices (T,V,3)``, ``neutral_timestep`` and one ``region__<name>`` array of
face indices per region; reading validates it (:func:`~faceparts_pipeline.rig.validate_rig`).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.rig import REGION_PREFIX, Rig, validate_rig


def write_rig_npz(rig: Rig) -> bytes:
    """Serialise a rig as an ``.npz`` archive (compressed)."""
    validate_rig(rig)
    arrays = {
        "faces": np.asarray(rig.faces, dtype=np.int32),
        "vertices": np.asarray(rig.vertices, dtype=np.float32),
        "neutral_timestep": np.asarray(rig.neutral_timestep, dtype=np.int64),
    }
    arrays.update({f"{REGION_PREFIX}{k}": np.asarray(v, dtype=np.int32) for k, v in rig.regions.items()})
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def read_rig_npz(data: bytes, source: str | Path) -> Rig:
    """Parse and validate a ``rig.npz``; errors name the file and the array."""
    try:
        archive = np.load(io.BytesIO(data), allow_pickle=False)
        arrays = {k: archive[k] for k in archive.files}
    except Exception as exc:  # zipfile / numpy raise many types on corrupt archives
        raise AvatarInputError(source, "archive", f"expected a readable .npz rig archive ({type(exc).__name__}: {exc})") from exc
    for key in ("faces", "vertices"):
        if key not in arrays:
            raise AvatarInputError(source, key, "missing array (a rig needs 'faces' and 'vertices')")
    neutral = arrays.get("neutral_timestep", np.asarray(0))
    if neutral.shape != () or neutral.dtype.kind not in "iu":
        raise AvatarInputError(source, "neutral_timestep", f"expected an integer scalar, found {neutral.dtype} {neutral.shape}")
    rig = Rig(
        faces=arrays["faces"].astype(np.int64) if arrays["faces"].dtype.kind in "iu" else arrays["faces"],
        vertices=arrays["vertices"],
        regions={
            k[len(REGION_PREFIX) :]: v.astype(np.int64) if v.dtype.kind in "iu" else v
            for k, v in arrays.items()
            if k.startswith(REGION_PREFIX)
        },
        neutral_timestep=int(neutral),
    )
    return validate_rig(rig, source)
