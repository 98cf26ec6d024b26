"""``TorchModelDataset``: a trained model as ``torch.save`` of a plain dict (state dict + config)."""

from __future__ import annotations

import io
from typing import Any

import torch

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset


class TorchModelDataset(BinaryFileDataset[dict[str, Any]]):
    """Saves and loads a checkpoint dict; tensors only, loaded with ``weights_only=True``."""

    def _decode(self, data: bytes, source: str) -> dict[str, Any]:
        try:
            return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
        except Exception as exc:  # torch raises many types for foreign or corrupt files
            raise ValueError(f"{source}: expected a checkpoint written by this project ({exc})") from exc

    def _encode(self, data: dict[str, Any]) -> bytes:
        buffer = io.BytesIO()
        torch.save(data, buffer)
        return buffer.getvalue()
