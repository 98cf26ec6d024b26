"""The files of a LAM avatar, read from its ``.zip`` or from the unpacked folder.

A LAM export is one folder (``skin.glb``, ``offset.ply``, ``animation.glb``, ``vertex_order.json``,
sometimes more), usually zipped, often under one top folder (``nyx/skin.glb``). Archives made on a
Mac carry ``__MACOSX/``, ``.DS_Store`` and ``._*`` entries, which are ignored.
"""

from __future__ import annotations

import hashlib
import io
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from faceparts_pipeline.errors import AvatarInputError

SKIN, OFFSET = "skin.glb", "offset.ply"
REQUIRED = (SKIN, OFFSET)


@dataclass(frozen=True)
class LamFiles:
    """The two members the project needs, with the archive they came from and its checksum."""

    source: str  # the .zip or the folder
    skin: bytes  # skin.glb
    offset: bytes  # offset.ply
    sha256: str  # of the .zip file, or of the two members of an unpacked folder
    members: dict[str, str]  # member name (skin.glb, offset.ply) -> its path inside the archive


def is_cruft(name: str) -> bool:
    """True for the metadata entries that macOS adds to archives (``__MACOSX/``, ``.DS_Store``, ``._*``)."""
    parts = PurePosixPath(name.replace("\\", "/")).parts
    return any(p == "__MACOSX" for p in parts) or bool(parts) and (parts[-1] == ".DS_Store" or parts[-1].startswith("._"))


def _locate(names: list[str], source: str) -> dict[str, str]:
    """Map each required member to its name in the archive: at the root or under one top folder."""
    files = [n for n in names if not n.endswith("/") and not is_cruft(n)]
    found: dict[str, str] = {}
    for wanted in REQUIRED:
        at_root = [n for n in files if n == wanted]
        nested = [n for n in files if len(PurePosixPath(n).parts) == 2 and PurePosixPath(n).name == wanted]
        candidates = at_root or nested
        if not candidates:
            shown = ", ".join(sorted(files)[:12]) or "nothing"
            raise AvatarInputError(
                source,
                wanted,
                f"missing member: a LAM avatar holds {' and '.join(REQUIRED)} (at its root or in one top folder); found {shown}",
            )
        if len(candidates) > 1:
            raise AvatarInputError(source, wanted, f"expected one {wanted}, found {len(candidates)}: {sorted(candidates)}")
        found[wanted] = candidates[0]
    folders = {str(PurePosixPath(n).parent) for n in found.values()}
    if len(folders) > 1:
        raise AvatarInputError(source, OFFSET, f"expected {SKIN} and {OFFSET} in the same folder, found {sorted(found.values())}")
    return found


def _zip_names(path: Path) -> list[str]:
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.namelist()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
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
    return _zip_names(path)


def is_lam(source: str | Path) -> bool:
    """Whether a ``.zip`` or folder holds a LAM avatar (``skin.glb`` and ``offset.ply``); never raises."""
    try:
        _locate(member_names(source), str(source))
    except AvatarInputError:
        return False
    return True


def read_lam_files(source: str | Path) -> LamFiles:
    """Read ``skin.glb`` and ``offset.ply`` of a LAM avatar; errors name the archive, the member and what was expected."""
    path = Path(source)
    names = member_names(path)
    located = _locate(names, str(path))
    if path.is_dir():
        data = {k: (path / v).read_bytes() for k, v in located.items()}
        digest = hashlib.sha256()
        for key in REQUIRED:
            digest.update(key.encode() + b"\0" + data[key])
        return LamFiles(str(path), data[SKIN], data[OFFSET], digest.hexdigest(), located)
    raw = path.read_bytes()
    data = {}
    try:
        with zipfile.ZipFile(path) as archive:
            for key, name in located.items():
                data[key] = archive.read(name)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as exc:
        member = next((k for k in REQUIRED if k not in data), None)
        raise AvatarInputError(
            str(path), located.get(member or "", member), f"expected a readable member of the .zip ({type(exc).__name__}: {exc})"
        ) from exc
    return LamFiles(str(path), data[SKIN], data[OFFSET], hashlib.sha256(raw).hexdigest(), located)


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
    _locate(member_names(path), str(path))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name in member_names(path):
            if not is_cruft(name):
                archive.writestr(f"{path.name}/{name}", (path / name).read_bytes())
    return buffer.getvalue()
