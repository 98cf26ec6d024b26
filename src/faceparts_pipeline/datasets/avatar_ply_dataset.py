"""``AvatarPLYDataset``: a GaussianAvatars ``point_cloud.ply`` (or plain 3DGS PLY) as a Gaussian table."""

from __future__ import annotations

from pathlib import PurePosixPath
from typing import Any

import pandas as pd

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.ply_io import read_gaussian_ply, write_gaussian_ply


class AvatarPLYDataset(BinaryFileDataset[pd.DataFrame]):
    """Loads a Gaussian PLY into the typed table of :mod:`faceparts_pipeline.gaussian_table`.

    The avatar id defaults to the PLY's folder name (``data/01_raw/avatars/<id>/point_cloud.ply``).

    Example catalog entry::

        "{avatar}.point_cloud":
          type: faceparts_pipeline.datasets.AvatarPLYDataset
          filepath: data/01_raw/avatars/{avatar}/point_cloud.ply
    """

    def __init__(self, *, filepath: str, avatar_id: str | None = None, **kwargs: Any) -> None:
        super().__init__(filepath=filepath, **kwargs)
        self._avatar_id = avatar_id

    def _decode(self, data: bytes, source: str) -> pd.DataFrame:
        avatar = self._avatar_id or PurePosixPath(self._filepath).parent.name
        return read_gaussian_ply(data, source, avatar_id=avatar)

    def _encode(self, data: pd.DataFrame) -> bytes:
        return write_gaussian_ply(data)

    def _describe(self) -> dict[str, Any]:
        return {**super()._describe(), "avatar_id": self._avatar_id}
