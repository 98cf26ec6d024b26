"""The viewer's "Download .ply": the shown avatar or one segment as a standard 3DGS PLY, the file splat tools read."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.globalize import standard_3dgs
from faceparts_pipeline.viewer import ViewerError, start
from faceparts_pipeline.viewer.app import WHOLE_AVATAR
from tests.test_splat_tools import stats
from tests.viewer.conftest import free_port


class Browser:
    """The page's end of viser's ``send_file_download``: keeps what the viewer sent."""

    def __init__(self) -> None:
        self.files: dict[str, bytes] = {}

    def send_file_download(self, filename: str, content: bytes, **_: object) -> None:
        self.files[filename] = content


def test_a_segment_downloads_as_a_ply_that_splat_transform_reads_whole(in_viewer_project, tmp_path):
    server, app = start(in_viewer_project, port=free_port(), avatar="tiny_00")
    try:
        shown = app.view.shown
        group = max(shown.groups, key=lambda g: g.count)
        browser = Browser()
        name = app.download(browser, group.key)
        assert name == f"tiny_00_{group.name}_{group.key}.ply" and "splat-transform" in app.status_md.content
        path = tmp_path / name
        path.write_bytes(browser.files[name])
        seen = stats(path)
        expected = standard_3dgs(shown.table, shown.rig, 0, group.index)
        assert seen["count"] == group.count == len(expected)
        for axis in gt.POSITION:
            assert seen["min"][axis] == pytest.approx(expected[axis].min(), abs=1e-5)
            assert seen["max"][axis] == pytest.approx(expected[axis].max(), abs=1e-5)
        whole = app.download(browser, WHOLE_AVATAR)
        (tmp_path / whole).write_bytes(browser.files[whole])
        assert stats(tmp_path / whole)["count"] == len(shown.table)
        with pytest.raises(ViewerError, match=r"no segment 'nope' in tiny_00"):
            app.download(browser, "nope")
        assert np.isfinite(expected[gt.POSITION].to_numpy()).all()
    finally:
        server.stop()
