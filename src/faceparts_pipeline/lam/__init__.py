"""LAM (Large Avatar Model) head avatars: ``skin.glb`` + ``offset.ply``, zipped or not, read as a table and a rig."""

from faceparts_pipeline.lam.avatar import read_lam, read_lam_folder
from faceparts_pipeline.lam.clip import read_clip
from faceparts_pipeline.lam.export import write_lam

__all__ = [
    "read_clip",
    "read_lam",
    "read_lam_folder",
    "write_lam",
]
