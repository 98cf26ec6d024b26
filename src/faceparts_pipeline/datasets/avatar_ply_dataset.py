"""``AvatarPLYDataset``: a GaussianAvatars ``point_cloud.ply`` (or plain 3DGS PLY) as a Gaussian table."""

from __future__ import annotations

from pathlib import PurePosixPath
from typing import Any

import pandas as pd
from kedro.io.core import get_filepath_str

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.ply_io import read_gaussian_ply, write_gaussian_ply
from faceparts_pipeline.splat_formats import read_splat


class AvatarPLYDataset(BinaryFileDataset[pd.DataFrame]):
    """Loads a Gaussian PLY into the typed table of :mod:`faceparts_pipeline.gaussian_table`.

    The avatar id defaults to the PLY's folder name (``data/01_raw/avatars/<id>/point_cloud.ply``).
    SuperSplat compressed PLYs are decoded transparently; when the PLY is absent but an antimatter15
    ``.splat`` of the same name lies beside it (``point_cloud.splat``), that is read instead.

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
        if source.endswith(".splat"):
            return read_splat(data, source, avatar_id=avatar)
        return read_gaussian_ply(data, source, avatar_id=avatar)

    def load(self) -> pd.DataFrame:
        splat = self._filepath.with_suffix(".splat")
        if self._version is None and not self._fs.exists(get_filepath_str(self._filepath, self._protocol)):
            path = get_filepath_str(splat, self._protocol)
            if self._fs.exists(path):
                with self._fs.open(path, mode="rb") as handle:
                    return self._decode(handle.read(), path)
        return super().load()

    def _encode(self, data: pd.DataFrame) -> bytes:
        return write_gaussian_ply(data)

    def _describe(self) -> dict[str, Any]:
        return {**super()._describe(), "avatar_id": self._avatar_id}
