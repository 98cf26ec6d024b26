"""The LAM avatar archive: a ``.zip`` of one LAM export, read from and written to bytes.

A LAM export is one folder (``skin.glb``, ``offset.ply``, ``animation.glb``, ``vertex_order.json``,
sometimes more), usually zipped, often under one top folder (``nyx/skin.glb``). Archives made on a
Mac carry ``__MACOSX/``, ``.DS_Store`` and ``._*`` entries, which are ignored. An unpacked folder is a
path, so :mod:`~faceparts_pipeline.formats.avatar_folder` reads it (with the same member rules).
"""

from __future__ import annotations

import hashlib
import io
import zipfile
from dataclasses import dataclass
from pathlib import PurePosixPath

from faceparts_pipeline.errors import AvatarInputError

SKIN, OFFSET = "skin.glb", "offset.ply"
REQUIRED = (SKIN, OFFSET)
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed: the same avatar gives the same bytes


@dataclass(frozen=True)
class LamFiles:
    """The two members the project needs, with the archive they came from and its checksum."""

    source: str  # the .zip or the folder
    skin: bytes  # skin.glb
    offset: bytes  # offset.ply
    sha256: str  # of the .zip file, or of the two members of an unpacked folder
    members: dict[str, str]  # member name (skin.glb, offset.ply) -> its path inside the archive


@dataclass(frozen=True)
class LamSource:
    """A LAM archive's members, read from zip bytes (the skin, the offsets and whatever else it carries)."""

    source: str
    folder: str  # the members' folder inside the zip ("" at the root)
    members: dict[str, bytes]  # file name inside the folder -> bytes (cruft dropped)


def is_cruft(name: str) -> bool:
    """True for the metadata entries that macOS adds to archives (``__MACOSX/``, ``.DS_Store``, ``._*``)."""
    parts = PurePosixPath(name.replace("\\", "/")).parts
    return any(p == "__MACOSX" for p in parts) or bool(parts) and (parts[-1] == ".DS_Store" or parts[-1].startswith("._"))


def locate_members(names: list[str], source: str) -> dict[str, str]:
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


def zip_names(data: bytes, source: str) -> list[str]:
    """The entries of a ``.zip`` (files and folders, cruft included), for listing and detection."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            return archive.namelist()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise AvatarInputError(source, "archive", f"expected a readable .zip archive ({type(exc).__name__}: {exc})") from exc


def read_lam_archive(data: bytes, source: str) -> LamFiles:
    """``skin.glb`` and ``offset.ply`` of a LAM ``.zip``; errors name the archive, the member and what was expected."""
    located = locate_members(zip_names(data, source), source)
    members = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            for key, name in located.items():
                members[key] = archive.read(name)
    except (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError) as exc:
        member = next((k for k in REQUIRED if k not in members), None)
        raise AvatarInputError(
            source, located.get(member or "", member), f"expected a readable member of the .zip ({type(exc).__name__}: {exc})"
        ) from exc
    return LamFiles(source, members[SKIN], members[OFFSET], hashlib.sha256(data).hexdigest(), located)


def read_lam_zip(data: bytes, source: str) -> LamSource:
    """Every member of a LAM ``.zip``'s folder (for rewriting it); a zip without ``skin.glb`` + ``offset.ply`` is refused."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        names = archive.namelist()
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise AvatarInputError(source, "archive", f"expected a LAM avatar .zip ({type(exc).__name__}: {exc})") from exc
    located = locate_members(names, source)
    folder = str(PurePosixPath(located[SKIN]).parent)
    folder = "" if folder == "." else folder
    members = {}
    with archive:
        for name in names:
            path = PurePosixPath(name)
            parent = "" if str(path.parent) == "." else str(path.parent)
            if name.endswith("/") or is_cruft(name) or parent != folder:
                continue
            members[path.name] = archive.read(name)
    return LamSource(source, folder, members)


def write_lam_zip(name: str, members: dict[str, bytes]) -> bytes:
    """A LAM ``.zip``: one folder entry (LAM's renderer takes the zip's last folder entry as the avatar), then its files."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(zipfile.ZipInfo(f"{name}/", date_time=_ZIP_TIME), b"")
        for member in sorted(members):
            info = zipfile.ZipInfo(f"{name}/{member}", date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, members[member])
    return buffer.getvalue()
