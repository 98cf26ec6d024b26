"""Reading LAM archives: zips from a Mac (cruft, top folder), unpacked folders, and the errors for broken ones."""

from __future__ import annotations

from pathlib import Path

import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.avatar_folder import read_lam_files
from faceparts_pipeline.formats.lam_archive import is_cruft
from faceparts_pipeline.lam import read_lam
from tests.lam.conftest import HEADS, TinyLam, build_offset_ply, mac_members, make_tiny, realdata_path, write_zip


def test_cruft_names() -> None:
    assert is_cruft("__MACOSX/p2-1/._skin.glb") and is_cruft("p2-1/.DS_Store") and is_cruft("._skin.glb")
    assert not is_cruft("p2-1/skin.glb") and not is_cruft("offset.ply")


def test_mac_zip_with_cruft_and_top_folder_loads(tiny_zip: Path, tiny: TinyLam) -> None:
    files = read_lam_files(tiny_zip)
    assert files.skin == tiny.skin and files.offset == tiny.offset_ply
    assert files.members == {"skin.glb": "tiny/skin.glb", "offset.ply": "tiny/offset.ply"}
    table, rig = read_lam(tiny_zip)
    assert len(table) == len(tiny.positions) and rig.num_vertices == len(tiny.positions)


def test_zip_at_root_and_unpacked_folder(tmp_path: Path, tiny: TinyLam) -> None:
    flat = write_zip(tmp_path / "flat.zip", {"skin.glb": tiny.skin, "offset.ply": tiny.offset_ply})
    folder = tmp_path / "unpacked"
    (folder / "head").mkdir(parents=True)
    (folder / "head" / "skin.glb").write_bytes(tiny.skin)
    (folder / "head" / "offset.ply").write_bytes(tiny.offset_ply)
    (folder / "head" / ".DS_Store").write_bytes(b"junk")
    a, _ = read_lam(flat)
    b, _ = read_lam(folder)
    assert a.equals(b)  # same Gaussians, whatever the packaging
    assert a.attrs["source_sha256"] != b.attrs["source_sha256"]  # checksums of the zip vs of the two members


def test_missing_member_is_named(tmp_path: Path, tiny: TinyLam) -> None:
    members = mac_members(tiny)
    del members["tiny/offset.ply"]
    path = write_zip(tmp_path / "no_offset.zip", members)
    with pytest.raises(AvatarInputError, match=r"no_offset\.zip, field 'offset\.ply': missing member") as info:
        read_lam(path)
    assert "tiny/skin.glb" in str(info.value)  # what was found instead


def test_wrong_vertex_count_names_both_counts(tmp_path: Path, tiny: TinyLam) -> None:
    other = make_tiny(n_gaussians=10)
    ply = build_offset_ply(other.offsets, other.rgb, other.opacity, other.scales, other.quats)
    path = write_zip(tmp_path / "short.zip", {"a/skin.glb": tiny.skin, "a/offset.ply": ply})
    with pytest.raises(AvatarInputError, match=r"short\.zip, field 'offset\.ply': expected 16 Gaussians .*found 10"):
        read_lam(path)


def test_broken_zip_names_the_archive(tmp_path: Path, tiny_zip: Path) -> None:
    broken = tmp_path / "broken.zip"
    broken.write_bytes(tiny_zip.read_bytes()[: len(tiny_zip.read_bytes()) // 2])
    with pytest.raises(AvatarInputError, match=r"broken\.zip, field 'archive': expected a readable \.zip"):
        read_lam(broken)
    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(AvatarInputError, match=r"garbage\.zip"):
        read_lam(garbage)


def test_broken_member_names_archive_and_member(tmp_path: Path, tiny: TinyLam) -> None:
    path = write_zip(tmp_path / "bad_skin.zip", {"x/skin.glb": b"not a glb", "x/offset.ply": tiny.offset_ply})
    with pytest.raises(AvatarInputError, match=r"bad_skin\.zip/x/skin\.glb, field 'glb'"):
        read_lam(path)
    path = write_zip(tmp_path / "bad_ply.zip", {"x/skin.glb": tiny.skin, "x/offset.ply": b"ply\nnonsense"})
    with pytest.raises(AvatarInputError, match=r"bad_ply\.zip/x/offset\.ply"):
        read_lam(path)


def test_missing_source(tmp_path: Path) -> None:
    with pytest.raises(AvatarInputError, match=r"nowhere\.zip: expected a LAM avatar"):
        read_lam(tmp_path / "nowhere.zip")


@pytest.mark.parametrize("head", sorted(HEADS))
def test_real_archives(head: str) -> None:
    files = read_lam_files(realdata_path(HEADS[head]))
    assert files.members == {"skin.glb": f"{head}/skin.glb", "offset.ply": f"{head}/offset.ply"}  # p2-1 has __MACOSX/
