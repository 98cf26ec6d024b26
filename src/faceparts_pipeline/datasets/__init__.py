"""Kedro datasets for avatar files: GaussianAvatars / 3DGS PLY and the rig archive."""

from faceparts_pipeline.datasets.avatar_ply_dataset import AvatarPLYDataset
from faceparts_pipeline.datasets.rig_dataset import RigDataset

__all__ = ["AvatarPLYDataset", "RigDataset"]
