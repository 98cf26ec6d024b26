"""LAM archives as datasets: the one an avatar was read from (``LamSourceDataset``), the ones written (``LamArchiveDataset``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kedro.io import AbstractDataset, DatasetError

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.formats.avatar_folder import find_lam, lam_archive_bytes


class LamArchiveDataset(BinaryFileDataset[bytes]):
    """A LAM avatar ``.zip`` as bytes, saved atomically (``versioned: true`` keeps earlier exports).

    Example catalog entry::

        "{avatar}.swap_lam_archives":
          type: partitions.PartitionedDataset
          path: data/07_model_output/swaps
          dataset: faceparts_pipeline.datasets.LamArchiveDataset
          filename_suffix: /lam.zip
    """

    def _decode(self, data: bytes, source: str) -> bytes:
        return data

    def _encode(self, data: bytes) -> bytes:
        if not isinstance(data, bytes | bytearray):
            raise DatasetError(f"{self._filepath}: expected the .zip archive as bytes, found {type(data).__name__}")
        return bytes(data)


class LamSourceDataset(AbstractDataset[None, dict | None]):
    """The LAM avatar in an avatar folder as ``{"source": path, "data": zip bytes}``, or ``None`` where there is none.

    The folder's ``*.zip`` holding ``skin.glb`` + ``offset.ply`` (or those files unpacked, zipped in memory):
    what the swap pipeline needs to write an edited LAM avatar back as a LAM archive. Read-only.
    """

    def __init__(self, *, filepath: str, metadata: dict[str, Any] | None = None) -> None:
        self._folder = Path(filepath)
        self.metadata = metadata

    def load(self) -> dict | None:
        source = find_lam(self._folder)
        if source is None:
            return None
        return {"source": str(source), "data": lam_archive_bytes(source)}

    def save(self, data: dict | None) -> None:
        raise DatasetError(f"{self._folder}: the source LAM archive is read-only (raw data is never modified)")

    def _exists(self) -> bool:
        return find_lam(self._folder) is not None

    def _describe(self) -> dict[str, Any]:
        return {"filepath": str(self._folder)}
