"""Which file of an avatar folder wins: the orders the two datasets ask, and the LAM avatar of a folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.avatar_folder import (
    FLAME_PARAMS,
    GAUSSIANS_ORDER,
    LAM,
    OWN,
    PLAIN,
    RIG_ORDER,
    SPLAT,
    find_lam,
    first_present,
)
from tests.lam.conftest import TinyLam, mac_members, make_tiny, write_zip


@pytest.fixture(scope="module")
def tiny() -> TinyLam:
    return make_tiny()


def test_the_first_present_source_of_each_order_wins():
    assert GAUSSIANS_ORDER == (OWN, SPLAT, LAM) and RIG_ORDER == (OWN, FLAME_PARAMS, LAM, PLAIN)
    assert first_present(RIG_ORDER, {LAM, FLAME_PARAMS}.__contains__) == FLAME_PARAMS
    assert first_present(GAUSSIANS_ORDER, {LAM, SPLAT, OWN}.__contains__) == OWN
    assert first_present(RIG_ORDER, set().__contains__) is None
    asked = []
    first_present(GAUSSIANS_ORDER, lambda source: asked.append(source) or source == SPLAT)
    assert asked == [OWN, SPLAT]  # asks in order and stops at the first found


def test_find_lam_in_avatar_folders(tmp_path: Path, tiny: TinyLam) -> None:
    assert find_lam(tmp_path) is None  # nothing there
    write_zip(tmp_path / "other.zip", {"readme.txt": b"not an avatar"})
    assert find_lam(tmp_path) is None
    write_zip(tmp_path / "head.zip", mac_members(tiny))
    assert find_lam(tmp_path) == tmp_path / "head.zip"
    write_zip(tmp_path / "head2.zip", mac_members(tiny))
    with pytest.raises(AvatarInputError, match="expected one LAM archive, found 2"):
        find_lam(tmp_path)
    (tmp_path / "skin.glb").write_bytes(tiny.skin)
    (tmp_path / "offset.ply").write_bytes(tiny.offset_ply)
    assert find_lam(tmp_path) == tmp_path  # the unpacked files win
