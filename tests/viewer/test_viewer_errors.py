"""What the viewer says when it cannot show something: unknown avatar, port in use, no avatars or segments yet."""

from __future__ import annotations

import socket

import pytest

from faceparts_pipeline.datasets import AvatarPLYDataset, RigDataset
from faceparts_pipeline.demo.avatars import synthesize_avatar
from faceparts_pipeline.viewer import ViewerError, check_port, start
from tests.viewer.conftest import free_port, make_project


def test_an_unknown_avatar_names_the_known_ones(in_viewer_project):
    with pytest.raises(ViewerError, match=r"unknown avatar 'nobody'.*known: \['tiny_00', 'tiny_01'"):
        start(in_viewer_project, port=free_port(), avatar="nobody")


def test_a_port_in_use_is_refused_with_the_port_named():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        port = sock.getsockname()[1]
        with pytest.raises(ViewerError, match=rf"port {port} on 127.0.0.1 is in use.*--port {port + 1}"):
            check_port("127.0.0.1", port)


def test_the_page_says_what_to_run_first(tmp_path, monkeypatch):
    project = make_project(tmp_path / "project")
    monkeypatch.chdir(project)
    server, app = start(project, port=free_port())  # nothing synthesized yet
    try:
        assert "No avatars in this project yet" in app.status_md.content and "make demo" in app.status_md.content
    finally:
        server.stop()
    avatar = synthesize_avatar("tiny_00", 0, num_gaussians=500, num_timesteps=2, seed=1)  # an avatar, no segments
    folder = project / "data" / "01_raw" / "avatars" / "tiny_00"
    AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).save(avatar.gaussians)
    RigDataset(filepath=str(folder / "rig.npz")).save(avatar.rig)
    server, app = start(project, port=free_port())
    try:
        assert app.view.shown.key == "tiny_00" and len(app.view.shown.table) == len(avatar.gaussians)  # drawn all the same
        for text in (app.status_md.content, app.transfer_md.content):
            assert "kedro run --pipelines=segment" in text and "make demo" in text, text
    finally:
        server.stop()
