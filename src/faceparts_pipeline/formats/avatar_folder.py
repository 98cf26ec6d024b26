"""Which file of an avatar folder an avatar is read from: the one place that says which file wins.

An avatar folder (``data/01_raw/avatars/<id>/``) may hold several of the formats of docs/formats.md; the
catalog's two datasets for it ask :func:`first_present` with these orders:

- the Gaussians (``AvatarPLYDataset``): its own PLY (``point_cloud.ply``), else the antimatter15 ``.splat``
  of the same name beside it, else a LAM avatar in the folder (a ``*.zip`` holding ``skin.glb`` +
  ``offset.ply``, or the two unpacked);
- the rig (``RigDataset``): its own ``rig.npz``, else GaussianAvatars' ``flame_param.npz`` (posed with the
  user's FLAME model), else the LAM avatar, else none for a plain 3DGS ``point_cloud.ply`` (no
  ``binding_0``); with none of these the rig is missing (an error naming what was looked for).

A versioned dataset (a pipeline's output) reads only its own file. The LAM avatar of a folder is found
(:func:`find_lam`) and read (:func:`read_lam_files`) here too: the unpacked ``skin.glb`` + ``offset.ply``
win over the one ``*.zip`` holding them; the archive's bytes are :mod:`~faceparts_pipeline.formats.lam_archive`'s.
"""

from __future__ import annotations

import hashlib
import io
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.lam_archive import (
    OFFSET,
    REQUIRED,
    SKIN,
    LamFiles,
    is_cruft,
    locate_members,
    read_lam_archive,
    zip_names,
)

OWN = "own"  # the dataset's own file (its filepath)
SPLAT = "splat"  # the own PLY's name with .splat
FLAME_PARAMS = "flame_param.npz"
LAM = "lam"  # a LAM avatar in the folder
PLAIN = "plain"  # a point_cloud.ply without binding_0: a plain 3DGS capture, no rig

POINT_CLOUD_FILE = "point_cloud.ply"
GAUSSIANS_ORDER: tuple[str, ...] = (OWN, SPLAT, LAM)
RIG_ORDER: tuple[str, ...] = (OWN, FLAME_PARAMS, LAM, PLAIN)


def first_present(order: Sequence[str], present: Callable[[str], bool]) -> str | None:
    """The first source of ``order`` that ``present`` finds, asking each in turn until one is; None if none is."""
    return next((source for source in order if present(source)), None)


def _zip_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise AvatarInputError(str(path), "archive", f"expected a readable .zip archive ({type(exc).__name__}: {exc})") from exc


def _folder_names(path: Path) -> list[str]:
    return [p.relative_to(path).as_posix() for p in sorted(path.glob("*")) + sorted(path.glob("*/*")) if p.is_file()]


def member_names(source: str | Path) -> list[str]:
    """The entries of a LAM ``.zip`` or folder (files only, cruft included), for listing and detection."""
    path = Path(source)
    if path.is_dir():
        return _folder_names(path)
    if not path.is_file():
        raise AvatarInputError(
            str(path), None, "expected a LAM avatar: a .zip archive or a folder holding skin.glb and offset.ply"
        )
    return zip_names(_zip_bytes(path), str(path))


def is_lam(source: str | Path) -> bool:
    """Whether a ``.zip`` or folder holds a LAM avatar (``skin.glb`` and ``offset.ply``); never raises."""
    try:
        locate_members(member_names(source), str(source))
    except AvatarInputError:
        return False
    return True


def read_lam_files(source: str | Path) -> LamFiles:
    """``skin.glb`` and ``offset.ply`` of a LAM ``.zip`` or unpacked folder; errors name it, the member and what was expected."""
    path = Path(source)
    if path.is_file():
        return read_lam_archive(_zip_bytes(path), str(path))
    located = locate_members(member_names(path), str(path))  # a folder (or the error naming a missing source)
    data = {k: (path / v).read_bytes() for k, v in located.items()}
    digest = hashlib.sha256()
    for key in REQUIRED:
        digest.update(key.encode() + b"\0" + data[key])
    return LamFiles(str(path), data[SKIN], data[OFFSET], digest.hexdigest(), located)


def find_lam(folder: str | Path) -> Path | None:
    """The LAM avatar in an avatar folder: the unpacked ``skin.glb`` + ``offset.ply``, else the one ``*.zip`` holding them."""
    folder = Path(folder)
    if not folder.is_dir():
        return None
    if is_lam(folder):
        return folder
    archives = [p for p in sorted(folder.glob("*.zip")) if not is_cruft(p.name) and is_lam(p)]
    if len(archives) > 1:
        raise AvatarInputError(
            str(folder), None, f"expected one LAM archive, found {len(archives)}: {[p.name for p in archives]}"
        )
    return archives[0] if archives else None


def lam_archive_bytes(source: str | Path) -> bytes:
    """A LAM avatar as ``.zip`` bytes: the archive itself, or an unpacked folder zipped in memory (under its name)."""
    path = Path(source)
    if path.is_file():
        return path.read_bytes()
    locate_members(member_names(path), str(path))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in member_names(path):
            if not is_cruft(name):
                archive.writestr(f"{path.name}/{name}", (path / name).read_bytes())
    return buffer.getvalue()
