"""Named regions of the demo head (sets of faces), fixed for the topology like FLAME's masks.

Regions are computed once on the reference identity, so every demo avatar shares them.
"""

from __future__ import annotations

import numpy as np

from faceparts_pipeline.demo import head_mesh as hm
from faceparts_pipeline.regions.vocabulary import REGION_ORDER


def face_regions(mesh: hm.HeadMesh) -> dict[str, np.ndarray]:
    """Face indices of each named region of the reference head."""
    c = mesh.vertices[mesh.faces].mean(axis=1)
    x, y, z = c.T
    head = mesh.face_part == "head"
    azimuth = np.arctan2(x, z - 0.0)  # 0 at the front
    front = np.cos(azimuth)
    facing = head & (front > 0.35)
    label = np.full(len(c), "", dtype=object)

    def put(name: str, mask: np.ndarray) -> None:
        label[mask] = name

    put("skin", head)
    put("forehead", facing & (y > hm.BROW_LEVEL + 0.008))
    for side, name in ((1.0, "left_cheek"), (-1.0, "right_cheek")):
        put(name, facing & (side * x > 0.022) & (y < hm.EYE_LEVEL - 0.012) & (y > hm.MOUTH - 0.004))
    # the beard's upper edge rises from the mouth corners towards the sideburns
    edge = np.minimum(hm.MOUTH - 0.006 + 0.75 * np.clip(np.abs(x) - 0.031, 0, None), hm.EYE_LEVEL - 0.034)
    lower = y < edge
    put("beard_zone", head & (front > -0.15) & lower & (y > -0.125))
    put("mustache_zone", facing & (np.abs(x) < 0.027) & (y > hm.MOUTH + 0.0095) & (y < hm.NOSE_TIP - 0.006))
    lips = ((x / 0.022) ** 2 + ((y - hm.MOUTH) / 0.009) ** 2) < 1
    put("lips", facing & lips)
    put(
        "nose",
        facing & (np.abs(x) < 0.016 + 0.008 * (y < hm.NOSE_TIP + 0.006)) & (y < hm.EYE_LEVEL + 0.004) & (y > hm.NOSE_TIP - 0.008),
    )
    for side, name in ((1.0, "left_brow"), (-1.0, "right_brow")):
        dx = side * x - 0.032
        put(
            name,
            facing
            & (np.abs(dx) < 0.022)
            & (np.abs(y - (hm.BROW_LEVEL + 0.003 - 6.0 * dx**2 - 0.08 * dx)) < 0.0055 - 0.08 * np.abs(dx)),
        )
    back = np.clip(-front, 0, 1)
    hairline = np.where(front > 0, 0.062 - 0.03 * (1 - front) ** 2, 0.032 - 0.095 * back)
    put("scalp", head & (y > hairline))
    for side, name in ((1.0, "left_ear"), (-1.0, "right_ear")):
        put(
            name,
            head
            & (side * x > 0.0)
            & (np.abs(np.sin(azimuth)) > 0.93)
            & (np.abs(y - (hm.EYE_LEVEL - 0.012)) < 0.022)
            & (np.abs(z + 0.008) < 0.02),
        )
    put("neck", mesh.face_part == "neck")
    put("clothing", mesh.face_part == "shoulders")
    put("left_eye", mesh.face_part == "left_eye")
    put("right_eye", mesh.face_part == "right_eye")
    return {name: np.flatnonzero(label == name) for name in REGION_ORDER if (label == name).any()}
