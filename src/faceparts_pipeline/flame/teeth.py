"""GaussianAvatars' teeth: 120 vertices and 168 faces appended to FLAME (5023/9976 -> 5143/10144).

GaussianAvatars binds Gaussians to these faces, so their order must be GaussianAvatars' own: eight
rings of 15 vertices built from the outer lip rings (upper/lower root and edge, front and back),
joined into six strips of 28 triangles whose diagonal flips at the middle column. The construction
is re-derived here; the two lip rings are FLAME vertex ids taken from GaussianAvatars'
``FlameMask`` (they are facts about FLAME's topology, not in ``FLAME_masks.pkl``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from faceparts_pipeline.formats.flame_model import FlameModel

LIP_OUTSIDE_RING_UPPER = [1713, 1715, 1716, 1735, 1696, 1694, 1657, 3543, 2774, 2811, 2813, 2850, 2833, 2832, 2830]
LIP_OUTSIDE_RING_LOWER = [1576, 1577, 1773, 1774, 1795, 1802, 1865, 3503, 2948, 2905, 2898, 2881, 2880, 2713, 2712]
RING = 15
NUM_TEETH_VERTICES, NUM_TEETH_FACES = 8 * RING, 6 * 2 * (RING - 1)
NECK_JOINT, JAW_JOINT = 1, 2
# ring order in the vertex block (offset = index * 15)
UR, LR, UE, LE, URB, UEB, LRB, LEB = range(8)
# per strip (ring a, ring b, triangles left of the middle column, right of it); triangles as corners
# of the quad (a_j, a_j+1, b_j, b_j+1) = (0, 1, 2, 3)
_P, _Q = ((0, 3, 2), (0, 1, 3)), ((0, 1, 2), (1, 3, 2))
_RP, _RQ = (tuple((t[0], t[2], t[1]) for t in s) for s in (_P, _Q))  # opposite winding, same first corner
_STRIPS = [
    (UR, UE, _P, _Q), (URB, UEB, _RP, _RQ), (UEB, UE, _RQ, _RP),  # upper teeth
    (LE, LR, _Q, _P), (LRB, LEB, _P, _Q), (LEB, LE, _Q, _P),  # lower teeth
]  # fmt: skip


def teeth_faces() -> np.ndarray:
    """``(168, 3)`` faces over the teeth block's own vertex ids (0..119), in GaussianAvatars' order."""
    faces = []
    for a, b, left, right in _STRIPS:
        for j in range(RING - 1):
            quad = (a * RING + j, a * RING + j + 1, b * RING + j, b * RING + j + 1)
            for tri in left if j < (RING - 1) // 2 else right:
                faces.append([quad[c] for c in tri])
    return np.asarray(faces, dtype=np.int64)


def teeth_vertices(v_template: np.ndarray) -> np.ndarray:
    """``(120, 3)`` teeth vertices placed behind the lips of the template, ring by ring."""
    upper, lower = v_template[LIP_OUTSIDE_RING_UPPER], v_template[LIP_OUTSIDE_RING_LOWER]
    gap = float(np.linalg.norm(upper - lower, axis=1).mean())
    middle = (upper + lower) / 2
    middle[:, 1] = middle[:, 1].mean()
    middle[:, 2] -= 1.5 * gap  # how far behind the lips
    up, back = np.array([0.0, gap, 0.0]), np.array([0.0, 0.0, gap])
    rings = [None] * 8
    rings[UE] = middle + 0.1 * up
    rings[UR] = rings[UE] + 2.0 * up
    rings[LE] = middle - 0.1 * up - 0.4 * back
    rings[LR] = rings[LE] - 2.0 * up
    thickness = 1.0 * back
    rings[URB], rings[UEB] = rings[UR] - thickness, rings[UE] - thickness
    rings[LRB], rings[LEB] = rings[LR] - thickness, rings[LE] - thickness
    return np.concatenate(rings)


def teeth_vertex_ids(num_vertices: int) -> dict[str, np.ndarray]:
    """Vertex ids of the upper and lower teeth once appended after ``num_vertices`` FLAME vertices."""
    ring = lambda r: num_vertices + r * RING + np.arange(RING)
    return {
        "teeth_upper": np.concatenate([ring(r) for r in (UR, UE, URB, UEB)]),
        "teeth_lower": np.concatenate([ring(r) for r in (LR, LE, LRB, LEB)]),
    }


def add_teeth(model: FlameModel) -> FlameModel:
    """The model with teeth: shape follows the lips, no pose correctives, upper teeth ride the neck joint, lower the jaw."""
    v = model.num_vertices
    if model.teeth:
        return model
    if v <= max(LIP_OUTSIDE_RING_UPPER + LIP_OUTSIDE_RING_LOWER):
        raise ValueError(f"{model.source}: teeth need FLAME's topology (5023 vertices), the model has {v}")
    n = NUM_TEETH_VERTICES
    shapedirs = np.concatenate([model.shapedirs, np.zeros((n, 3, model.shapedirs.shape[2]))])
    shape = model.shapedirs[:, :, : model.num_shape]
    lips = (shape[LIP_OUTSIDE_RING_UPPER] + shape[LIP_OUTSIDE_RING_LOWER]) / 2
    shapedirs[v:, :, : model.num_shape] = np.tile(lips, (8, 1, 1))
    weights = np.concatenate([model.weights, np.zeros((n, model.weights.shape[1]))])
    ids = teeth_vertex_ids(v)
    weights[ids["teeth_upper"], NECK_JOINT] = 1.0
    weights[ids["teeth_lower"], JAW_JOINT] = 1.0
    return replace(
        model,
        v_template=np.concatenate([model.v_template, teeth_vertices(model.v_template)]),
        shapedirs=shapedirs,
        posedirs=np.concatenate([model.posedirs, np.zeros((n, 3, model.posedirs.shape[2]))]),
        j_regressor=np.concatenate([model.j_regressor, np.zeros((model.j_regressor.shape[0], n))], axis=1),
        weights=weights,
        faces=np.concatenate([model.faces, teeth_faces() + v]),
        teeth=True,
    )
