"""The LAM archive over bytes: a written zip reads back as written; a Mac's zip reads; bad ones are named."""

from __future__ import annotations

import hashlib
import io
import zipfile

import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.lam_archive import read_lam_archive, read_lam_zip, write_lam_zip
from tests.lam.conftest import HEADS, TinyLam, mac_members, make_tiny, realdata_path


@pytest.fixture(scope="module")
def tiny() -> TinyLam:
    return make_tiny()


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def test_a_written_archive_reads_back_as_written(tiny: TinyLam) -> None:
    members = {"skin.glb": tiny.skin, "offset.ply": tiny.offset_ply, "animation.glb": b"anim"}
    data = write_lam_zip("head", members)
    assert write_lam_zip("head", members) == data  # fixed timestamps: the same avatar, the same bytes
    back = read_lam_zip(data, "head.zip")
    assert back.folder == "head" and back.members == members
    assert zipfile.ZipFile(io.BytesIO(data)).namelist()[0] == "head/"  # LAM's renderer takes the folder entry
    files = read_lam_archive(data, "head.zip")
    assert (files.skin, files.offset, files.sha256) == (tiny.skin, tiny.offset_ply, hashlib.sha256(data).hexdigest())
    assert files.members == {"skin.glb": "head/skin.glb", "offset.ply": "head/offset.ply"}


def test_a_mac_zip_drops_its_cruft(tiny: TinyLam) -> None:
    source = read_lam_zip(_zip(mac_members(tiny)), "mac.zip")
    assert source.folder == "tiny" and sorted(source.members) == ["animation.glb", "offset.ply", "skin.glb", "vertex_order.json"]


def test_errors_name_the_archive_the_member_and_what_was_expected(tiny: TinyLam) -> None:
    with pytest.raises(AvatarInputError, match=r"^x\.zip, field 'archive': expected a readable \.zip archive"):
        read_lam_archive(b"PK\x03\x04 not really", "x.zip")
    with pytest.raises(AvatarInputError, match=r"^x\.zip, field 'archive': expected a LAM avatar \.zip"):
        read_lam_zip(b"not a zip", "x.zip")
    with pytest.raises(AvatarInputError, match=r"^y\.zip, field 'offset\.ply': missing member.*found a/skin\.glb"):
        read_lam_archive(_zip({"a/skin.glb": tiny.skin}), "y.zip")
    with pytest.raises(AvatarInputError, match=r"^z\.zip, field 'skin\.glb': expected one skin\.glb, found 2"):
        read_lam_zip(_zip({"a/skin.glb": b"", "b/skin.glb": b"", "a/offset.ply": b""}), "z.zip")


@pytest.mark.parametrize("head", sorted(HEADS))
def test_real_archives_from_bytes(head: str) -> None:
    path = realdata_path(HEADS[head])
    data = path.read_bytes()
    files = read_lam_archive(data, str(path))
    assert files.members == {"skin.glb": f"{head}/skin.glb", "offset.ply": f"{head}/offset.ply"}
    source = read_lam_zip(data, str(path))
    assert source.members["skin.glb"] == files.skin and source.members["offset.ply"] == files.offset
    assert read_lam_zip(write_lam_zip(head, source.members), "again.zip").members == source.members
