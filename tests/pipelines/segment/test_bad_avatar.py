"""One bad avatar in a list: a clear error naming its file and field; the other avatars' results intact."""

from __future__ import annotations

import pytest


def _snapshot(folder):
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_truncated_avatar_fails_by_name_and_leaves_the_others_intact(project, run_pipeline):
    run_pipeline("synthesize")
    run_pipeline("segment")
    out = project / "data" / "07_model_output"
    before = _snapshot(out / "tiny_00")
    bad = project / "data" / "01_raw" / "avatars" / "tiny_01" / "point_cloud.ply"
    bad.write_bytes(bad.read_bytes()[: len(bad.read_bytes()) // 2])
    with pytest.raises(Exception) as info:
        run_pipeline("segment")
    message = str(info.value) + str(info.value.__cause__ or "")
    assert "tiny_01/point_cloud.ply" in message and "field '" in message
    after = _snapshot(out / "tiny_00")
    assert all(after[k] == v for k, v in before.items())  # earlier results untouched (new versions may be added)
    tiny_01 = _snapshot(out / "tiny_01")
    assert not any(".tmp" in str(p) or p.name.startswith(".") for p in tiny_01)  # nothing half-written
