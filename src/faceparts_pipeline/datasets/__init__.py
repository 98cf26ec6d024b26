"""Kedro datasets: GaussianAvatars / 3DGS PLY, the rig archive, LAM archives, and pictures (PNG, GIF)."""

from faceparts_pipeline.datasets.avatar_ply_dataset import AvatarPLYDataset
from faceparts_pipeline.datasets.lam_archive_dataset import LamArchiveDataset, LamSourceDataset
from faceparts_pipeline.datasets.picture_datasets import AnimationDataset, ImageDataset
from faceparts_pipeline.datasets.rig_dataset import RigDataset
from faceparts_pipeline.datasets.torch_model_dataset import TorchModelDataset

__all__ = [
    "AnimationDataset",
    "AvatarPLYDataset",
    "ImageDataset",
    "LamArchiveDataset",
    "LamSourceDataset",
    "RigDataset",
    "TorchModelDataset",
]
