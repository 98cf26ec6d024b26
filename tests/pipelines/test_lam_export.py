"""``faceparts-pipeline export``: an avatar of the catalog written as a LAM archive, and the requests it refuses."""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.cli import cli
from faceparts_pipeline.formats.gaussian_ply import write_gaussian_ply
from faceparts_pipeline.formats.rig_npz import write_rig_npz
from faceparts_pipeline.globalize import globalize
from faceparts_pipeline.lam import read_lam
from tests.lam.conftest import mac_members, make_tiny, write_zip


def _tiny_avatar(project, name: str = "tiny"):
    folder = project / "data" / "01_raw" / "avatars" / name
    folder.mkdir(parents=True)
    return write_zip(folder / f"{name}.zip", mac_members(make_tiny(), top=name))


def test_export_writes_a_catalog_avatar_as_a_lam_archive(project):
    source = _tiny_avatar(project)
    out = project / "exports" / "tiny_again.zip"
    result = CliRunner().invoke(cli, ["export", "tiny", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "tiny_again.zip: tiny as a LAM archive" in result.output
    table, rig = read_lam(source)
    back, back_rig = read_lam(out)
    for t in range(rig.num_timesteps):
        a, b = globalize(table, rig, t), globalize(back, back_rig, t)
        assert np.abs(a[gt.POSITION].to_numpy() - b[gt.POSITION].to_numpy()).max() < 1e-5


def test_export_refuses_bad_requests_and_leaves_no_archive(project, monkeypatch):
    source = _tiny_avatar(project)
    runner = CliRunner()
    # an avatar with no LAM archive of its own (a GaussianAvatars copy of the tiny head)
    table, rig = read_lam(source)
    plain = project / "data" / "01_raw" / "avatars" / "plain"
    plain.mkdir()
    (plain / "point_cloud.ply").write_bytes(write_gaussian_ply(table))
    (plain / "rig.npz").write_bytes(write_rig_npz(rig))
    out = project / "plain.zip"
    result = runner.invoke(cli, ["export", "plain", "--out", str(out)])
    assert result.exit_code != 0 and "no LAM archive found for plain" in result.output and "--lam" in result.output
    # ... which works once told the archive it is on
    result = runner.invoke(cli, ["export", "plain", "--out", str(out), "--lam", str(source)])
    assert result.exit_code == 0, result.output
    out.unlink()
    # a source that is not a LAM archive
    other = write_zip(project / "scene.zip", {"scene/point_cloud.ply": b"ply"})
    result = runner.invoke(cli, ["export", "plain", "--out", str(out), "--lam", str(other)])
    assert result.exit_code != 0 and "scene.zip, field 'skin.glb'" in result.output
    # an unwritable target: its folder is a file
    blocker = project / "blocker"
    blocker.write_text("a file, not a folder")
    result = runner.invoke(cli, ["export", "tiny", "--out", str(blocker / "tiny.zip")])
    assert result.exit_code != 0 and "cannot write" in result.output
    result = runner.invoke(cli, ["export", "tiny", "--out", str(project / "tiny.glb")])
    assert result.exit_code != 0 and "expected a .zip path" in result.output
    # a mesh past what LAM's renderer holds (its texture made one texel too small for the tiny head's 16 x 4)
    monkeypatch.setattr("faceparts_pipeline.lam.export.MORPH_TEXELS", 16 * 4 - 1)
    result = runner.invoke(cli, ["export", "tiny", "--out", str(out)])
    assert result.exit_code != 0 and "expected at most 15 vertices for LAM's renderer" in result.output
    assert not out.exists() and not list(project.glob("*.zip.*")) and not list(project.glob(".tmp-*"))
