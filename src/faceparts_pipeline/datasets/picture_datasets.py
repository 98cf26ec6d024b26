"""Pictures as catalog entries: a still image (PNG/JPEG) and an animation (GIF), written atomically."""

from __future__ import annotations

import io
from pathlib import PurePosixPath
from typing import Any

from PIL import Image

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset


class ImageDataset(BinaryFileDataset[Image.Image]):
    """A PIL image; the format follows the file extension (``.png``, ``.jpg``).

    ``save_args`` go to ``PIL.Image.save`` (e.g. ``compress_level: 1`` for PNGs written to be read
    back at once: 3x faster to encode than PIL's default 6, ~8% larger on the project's renders).
    """

    def __init__(self, *, filepath: str, save_args: dict[str, Any] | None = None, **kwargs: Any) -> None:
        super().__init__(filepath=filepath, **kwargs)
        self._save_args = dict(save_args or {})

    def _decode(self, data: bytes, source: str) -> Image.Image:
        image = Image.open(io.BytesIO(data))
        image.load()
        return image

    def _encode(self, data: Image.Image) -> bytes:
        buffer = io.BytesIO()
        fmt = {".jpg": "JPEG", ".jpeg": "JPEG"}.get(PurePosixPath(self._filepath).suffix.lower(), "PNG")
        data.save(buffer, format=fmt, **self._save_args)
        return buffer.getvalue()

    def _describe(self) -> dict[str, Any]:
        return {**super()._describe(), "save_args": self._save_args}


class AnimationDataset(BinaryFileDataset[list[Image.Image]]):
    """A list of frames as a looping animated GIF."""

    def __init__(self, *, filepath: str, fps: float = 8.0, **kwargs: Any) -> None:
        super().__init__(filepath=filepath, **kwargs)
        self._fps = fps

    def _decode(self, data: bytes, source: str) -> list[Image.Image]:
        image = Image.open(io.BytesIO(data))
        frames = []
        for index in range(getattr(image, "n_frames", 1)):
            image.seek(index)
            frames.append(image.convert("RGB"))
        return frames

    def _encode(self, data: list[Image.Image]) -> bytes:
        if not data:
            raise ValueError(f"{self._filepath}: an animation needs at least one frame")
        buffer = io.BytesIO()
        first, *rest = [frame.convert("RGB") for frame in data]
        first.save(buffer, format="GIF", save_all=True, append_images=rest, duration=int(1000 / self._fps), loop=0)
        return buffer.getvalue()

    def _describe(self) -> dict[str, Any]:
        return {**super()._describe(), "fps": self._fps}
