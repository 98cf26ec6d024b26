"""LAM (Large Avatar Model) head avatars: ``skin.glb`` + ``offset.ply``, zipped or not, read as a table and a rig."""

from faceparts_pipeline.lam.archive import find_lam, is_lam, read_lam_files
from faceparts_pipeline.lam.avatar import read_lam, read_lam_folder
from faceparts_pipeline.lam.clip import ArkitClip, parse_clip, read_clip
from faceparts_pipeline.lam.export import write_lam
from faceparts_pipeline.lam.gltf import HeadMesh, read_head_mesh

__all__ = [
    "ArkitClip",
    "HeadMesh",
    "find_lam",
    "is_lam",
    "parse_clip",
    "read_clip",
    "read_head_mesh",
    "read_lam",
    "read_lam_files",
    "read_lam_folder",
    "write_lam",
]
