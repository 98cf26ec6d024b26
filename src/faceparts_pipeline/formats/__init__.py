"""Avatar file formats: one module per format, each a pair of pure functions over bytes (read, write) with its errors.

- :mod:`~faceparts_pipeline.formats.gaussian_ply`: 3DGS / GaussianAvatars PLY (``binding_0``), SuperSplat compressed PLY
- :mod:`~faceparts_pipeline.formats.splat`: antimatter15 ``.splat``
- :mod:`~faceparts_pipeline.formats.flame_params`: GaussianAvatars' ``flame_param.npz``
- :mod:`~faceparts_pipeline.formats.flame_model`: the FLAME model and mask pickles (read only)
- :mod:`~faceparts_pipeline.formats.lam_archive`: the LAM avatar ``.zip``
- :mod:`~faceparts_pipeline.formats.gltf_mesh`: the glTF head mesh of a LAM ``skin.glb`` (read only)
- :mod:`~faceparts_pipeline.formats.rig_npz`: the project's ``rig.npz``
- :mod:`~faceparts_pipeline.formats.avatar_folder`: which file of an avatar folder wins (the one module over paths)

Errors are :class:`~faceparts_pipeline.errors.AvatarInputError`: the file (``source``), the field, what was
expected. docs/formats.md has the table of formats, functions and the datasets over them.
"""
