"""A :class:`~faceparts_pipeline.rig.Rig` from a FLAME model and ``flame_param.npz`` (GaussianAvatars' way)."""

from __future__ import annotations

import numpy as np

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.flame.lbs import blend_shapes, skin
from faceparts_pipeline.flame.teeth import NUM_TEETH_FACES, NUM_TEETH_VERTICES, add_teeth, teeth_vertex_ids
from faceparts_pipeline.formats.flame_model import FlameModel
from faceparts_pipeline.formats.flame_params import FlameParams
from faceparts_pipeline.rig import Rig, validate_rig


def model_for_binding(model: FlameModel, max_binding: int, source: str) -> FlameModel:
    """The model, with GaussianAvatars' teeth when the avatar's binding reaches past FLAME's own faces."""
    faces = len(model.faces)
    if max_binding < faces:
        return model
    if max_binding < faces + NUM_TEETH_FACES:
        return add_teeth(model)
    raise AvatarInputError(
        source, "binding_0", f"expected face indices below {faces + NUM_TEETH_FACES} (FLAME + teeth), found {max_binding}"
    )


def tracked_vertex_counts(model: FlameModel) -> tuple[int, int]:
    """The vertex counts a ``flame_param.npz`` may have been tracked with: FLAME's own, and with GaussianAvatars' teeth."""
    return model.num_vertices, model.num_vertices + NUM_TEETH_VERTICES


def gaussian_avatars_model(
    model: FlameModel, params: FlameParams, max_binding: int | None, params_source: str, ply_source: str
) -> FlameModel:
    """The model a GaussianAvatars avatar was tracked with: teeth where its offsets or its ``binding_0`` need them."""
    if params.offset_vertices == tracked_vertex_counts(model)[1]:
        model = add_teeth(model)
    if max_binding is not None:
        model = model_for_binding(model, max_binding, ply_source)
    if params.offset_vertices not in (None, model.num_vertices):
        raise AvatarInputError(
            params_source, "static_offset", f"expected {model.num_vertices} vertices, found {params.offset_vertices}"
        )
    return model


def region_faces(faces: np.ndarray, vertex_ids: np.ndarray) -> np.ndarray:
    """Faces whose three vertices all lie in a vertex mask."""
    inside = np.zeros(int(faces.max()) + 1, dtype=bool)
    inside[vertex_ids[vertex_ids <= faces.max()]] = True
    return np.flatnonzero(inside[faces].all(axis=1))


def neutral_timestep(params: FlameParams) -> int:
    """The timestep closest to a neutral face: smallest expression and jaw opening."""
    return int(np.argmin(np.linalg.norm(params.expr, axis=1) + np.linalg.norm(params.pose[:, 2], axis=1)))


def flame_rig(model: FlameModel, params: FlameParams, masks: dict[str, np.ndarray] | None = None, source: str = "") -> Rig:
    """Vertices at every timestep (shape, expression, static/dynamic offsets, pose, translation) and named regions."""
    shaped = blend_shapes(model, params.shape, params.expr)
    if params.static_offset is not None:
        shaped = shaped + params.static_offset[None]
    if params.dynamic_offset is not None:
        shaped = shaped + params.dynamic_offset
    vertices = skin(model, shaped, params.pose) + params.translation[:, None, :]
    regions = {name: region_faces(model.faces, ids) for name, ids in (masks or {}).items()}
    if model.teeth:
        teeth = teeth_vertex_ids(model.num_vertices - NUM_TEETH_VERTICES)
        regions["teeth"] = region_faces(model.faces, np.concatenate(list(teeth.values())))
    rig = Rig(model.faces, vertices.astype(np.float32), regions, neutral_timestep(params))
    return validate_rig(rig, source)
