"""Shared base for single-file, versionable datasets, following kedro-datasets' own file datasets."""

from __future__ import annotations

from copy import deepcopy
from pathlib import PurePosixPath
from typing import Any, Generic, TypeVar

import fsspec
from kedro.io.core import AbstractVersionedDataset, DatasetError, Version, get_filepath_str, get_protocol_and_path

from faceparts_pipeline.atomic import atomic_write_bytes

T = TypeVar("T")


class BinaryFileDataset(AbstractVersionedDataset[T, T], Generic[T]):
    """Loads and saves one file through fsspec; subclasses only decode and encode bytes."""

    def __init__(
        self,
        *,
        filepath: str,
        version: Version | None = None,
        credentials: dict[str, Any] | None = None,
        fs_args: dict[str, Any] | None = None,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        protocol, path = get_protocol_and_path(filepath, version)
        self._protocol = protocol
        self._fs_args = deepcopy(fs_args) or {}
        self._fs = fsspec.filesystem(protocol, **(deepcopy(credentials) or {}), **self._fs_args)
        self.metadata = metadata
        super().__init__(
            filepath=PurePosixPath(path),
            version=version,
            exists_function=self._fs.exists,
            glob_function=self._fs.glob,
        )

    def _decode(self, data: bytes, source: str) -> T:
        raise NotImplementedError

    def _encode(self, data: T) -> bytes:
        raise NotImplementedError

    def load(self) -> T:
        path = get_filepath_str(self._get_load_path(), self._protocol)
        with self._fs.open(path, mode="rb") as handle:
            return self._decode(handle.read(), path)

    def save(self, data: T) -> None:
        path = get_filepath_str(self._get_save_path(), self._protocol)
        payload = self._encode(data)
        atomic_write_bytes(path, payload, self._fs)
        self._invalidate_cache()

    def _exists(self) -> bool:
        try:
            path = get_filepath_str(self._get_load_path(), self._protocol)
        except DatasetError:
            return False
        return self._fs.exists(path)

    def _describe(self) -> dict[str, Any]:
        return {"filepath": self._filepath, "protocol": self._protocol, "version": self._version}

    def _release(self) -> None:
        super()._release()
        self._invalidate_cache()

    def _invalidate_cache(self) -> None:
        self._fs.invalidate_cache(get_filepath_str(self._filepath, self._protocol))
