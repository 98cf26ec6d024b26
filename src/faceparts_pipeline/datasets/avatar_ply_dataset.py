"""``AvatarPLYDataset``: a GaussianAvatars ``point_cloud.ply`` (or plain 3DGS PLY) as a Gaussian table."""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from typing import Any

import pandas as pd
from kedro.io.core import get_filepath_str

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.formats.avatar_folder import GAUSSIANS_ORDER, LAM, OWN, SPLAT, find_lam, first_present
from faceparts_pipeline.formats.gaussian_ply import read_gaussian_ply, write_gaussian_ply
from faceparts_pipeline.formats.splat import read_splat, write_splat
from faceparts_pipeline.lam import read_lam_folder


class AvatarPLYDataset(BinaryFileDataset[pd.DataFrame]):
    """Loads a Gaussian PLY into the typed table of :mod:`faceparts_pipeline.gaussian_table`.

    The avatar id defaults to the PLY's folder name (``data/01_raw/avatars/<id>/point_cloud.ply``).
    SuperSplat compressed PLYs are decoded transparently. Which file of the folder it reads is
    :data:`~faceparts_pipeline.formats.avatar_folder.GAUSSIANS_ORDER`: ``point_cloud.ply`` > an antimatter15
    ``point_cloud.splat`` beside it > a LAM avatar in the same folder, read by
    :func:`faceparts_pipeline.lam.read_lam` with the clip ``arkit_clip.json`` beside it, else ``lam_clip``,
    else the project's own; :class:`RigDataset` reads the same LAM avatar into the matching rig.

    Example catalog entry::

        "{avatar}.point_cloud":
          type: faceparts_pipeline.datasets.AvatarPLYDataset
          filepath: data/01_raw/avatars/{avatar}/point_cloud.ply
          lam_clip: ${globals:lam.clip,null}          # ARKit clip JSON for LAM avatars (optional)
          lam_timesteps: ${globals:lam.timesteps,20}  # rig timesteps of LAM avatars
    """

    def __init__(
        self,
        *,
        filepath: str,
        avatar_id: str | None = None,
        lam_clip: str | None = None,
        lam_timesteps: int = 20,
        **kwargs: Any,
    ) -> None:
        super().__init__(filepath=filepath, **kwargs)
        self._avatar_id = avatar_id
        self._lam_clip, self._lam_timesteps = lam_clip, lam_timesteps

    def _decode(self, data: bytes, source: str) -> pd.DataFrame:
        avatar = self._avatar_id or PurePosixPath(self._filepath).parent.name
        if source.endswith(".splat"):
            return read_splat(data, source, avatar_id=avatar)
        return read_gaussian_ply(data, source, avatar_id=avatar)

    def load(self) -> pd.DataFrame:
        if self._version is not None:
            return super().load()
        source = first_present(GAUSSIANS_ORDER, self._present)
        if source == SPLAT:
            path = get_filepath_str(self._filepath.with_suffix(".splat"), self._protocol)
            with self._fs.open(path, mode="rb") as handle:
                return self._decode(handle.read(), path)
        if source == LAM:
            folder = Path(get_filepath_str(self._filepath.parent, "file"))
            return read_lam_folder(folder, self._lam_clip, self._lam_timesteps, self._avatar_id or folder.name)[0]
        return super().load()  # the own PLY, or the missing-file error naming it

    def _present(self, source: str) -> bool:
        """Whether the folder holds ``source`` (an :mod:`~faceparts_pipeline.formats.avatar_folder` name)."""
        if source == OWN:
            return self._fs.exists(get_filepath_str(self._filepath, self._protocol))
        if source == SPLAT:
            return self._fs.exists(get_filepath_str(self._filepath.with_suffix(".splat"), self._protocol))
        return self._protocol == "file" and find_lam(get_filepath_str(self._filepath.parent, "file")) is not None

    def _encode(self, data: pd.DataFrame) -> bytes:
        if str(self._filepath).endswith(".splat"):  # as _decode reads it
            return write_splat(data)
        return write_gaussian_ply(data)

    def _exists(self) -> bool:
        if super()._exists():
            return True
        return self._version is None and self._present(LAM)

    def _describe(self) -> dict[str, Any]:
        return {
            **super()._describe(),
            "avatar_id": self._avatar_id,
            "lam_clip": self._lam_clip,
            "lam_timesteps": self._lam_timesteps,
        }
