"""Write files atomically: write to a temporary sibling, then rename over the target."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import fsspec


def atomic_write_bytes(path: str | Path, data: bytes, fs: fsspec.AbstractFileSystem | None = None) -> None:
    """Write ``data`` to ``path`` so that readers never see a half-written file."""
    fs = fs or fsspec.filesystem("file")
    path = str(path)
    parent = os.path.dirname(path) or "."
    if getattr(fs, "protocol", None) in ("file", ("file", "local"), "local") or "file" in getattr(fs, "protocol", ()):
        os.makedirs(parent, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=parent)
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return
    # Remote filesystems: write a temporary object and move it into place.
    fs.makedirs(parent, exist_ok=True)
    tmp = f"{parent}/.tmp-{os.getpid()}-{os.path.basename(path)}"
    with fs.open(tmp, "wb") as handle:
        handle.write(data)
    fs.mv(tmp, path)
