"""Avatar file formats. So far: :mod:`~faceparts_pipeline.formats.avatar_folder`, which file of an avatar folder wins.

The readers and writers themselves are still ``ply_io.py``, ``splat_formats.py``, ``rig.py``, ``flame/`` and
``lam/`` (docs/formats.md, "Where the readers are").
"""
