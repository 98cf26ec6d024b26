"""Errors raised for bad user input: each names the file, the field and what was expected."""

from __future__ import annotations

from pathlib import Path


class AvatarInputError(ValueError):
    """A user-supplied avatar file (PLY, rig, npz) does not hold what the project expects."""

    def __init__(self, source: str | Path | None, field: str | None, expected: str) -> None:
        self.source = str(source) if source is not None else "<in-memory>"
        self.field = field
        self.expected = expected
        where = f"{self.source}" + (f", field '{field}'" if field else "")
        super().__init__(f"{where}: {expected}")
