"""antimatter15 ``.splat``: files as its converter writes them read back; the project's writer reads back as written."""

from __future__ import annotations

import numpy as np
import pytest

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats.splat import SPLAT_DTYPE, read_splat, write_splat
from tests.conftest import random_table


def _plain(n: int = 600, degree: int = 0):
    table = random_table(n, degree, None, seed=3)
    table[gt.SCALE] = np.float32(-4.0) + table[gt.SCALE] * np.float32(0.3)
    table[gt.F_DC] = table[gt.F_DC] * np.float32(0.5)
    rot = table[gt.ROTATION].to_numpy(np.float64)
    rot = rot * np.sign(rot[:, :1])  # w >= 0 (q and -q are one rotation)
    table[gt.ROTATION] = rot.astype(np.float32)
    return table


def _encode_splat(table) -> bytes:  # as antimatter15/splat's convert.py writes it
    out = np.zeros(len(table), dtype=[("xyz", "<f4", 3), ("scale", "<f4", 3), ("rgba", "u1", 4), ("rot", "u1", 4)])
    out["xyz"] = table[gt.POSITION].to_numpy()
    out["scale"] = np.exp(table[gt.SCALE].to_numpy())
    rgb = 0.5 + gt.SH_C0 * table[gt.F_DC].to_numpy()
    alpha = 1 / (1 + np.exp(-table[gt.OPACITY].to_numpy()))
    out["rgba"] = np.clip(np.c_[rgb, alpha] * 255, 0, 255).astype(np.uint8)
    q = table[gt.ROTATION].to_numpy()
    out["rot"] = np.clip(q / np.linalg.norm(q, axis=1, keepdims=True) * 128 + 128, 0, 255).astype(np.uint8)
    return out.tobytes()


def test_splat_files_read_as_plain_3dgs(tmp_path):
    table = _plain()
    back = read_splat(_encode_splat(table), "x/cap/point_cloud.splat")
    assert back.attrs[gt.ATTR_SH_DEGREE] == 0 and gt.BINDING not in back.columns and back.attrs[gt.ATTR_AVATAR] == "cap"
    np.testing.assert_array_equal(back[gt.POSITION].to_numpy(), table[gt.POSITION].to_numpy())
    np.testing.assert_allclose(back[gt.SCALE].to_numpy(), table[gt.SCALE].to_numpy(), atol=1e-5)
    rgb = 0.5 + gt.SH_C0 * back[gt.F_DC].to_numpy()
    np.testing.assert_allclose(rgb, np.clip(0.5 + gt.SH_C0 * table[gt.F_DC].to_numpy(), 0, 1), atol=1 / 255 + 1e-6)
    dots = np.abs((back[gt.ROTATION].to_numpy() * table[gt.ROTATION].to_numpy()).sum(axis=1))
    assert dots.min() > 0.99  # 8-bit quaternions
    folder = tmp_path / "cap"
    folder.mkdir()
    (folder / "point_cloud.splat").write_bytes(_encode_splat(table))
    loaded = AvatarPLYDataset(filepath=str(folder / "point_cloud.ply")).load()  # the catalog's path finds the .splat
    assert len(loaded) == len(table)
    with pytest.raises(AvatarInputError, match="multiple of 32"):
        read_splat(b"\0" * 33, "bad.splat")


def test_written_splat_reads_back_as_written():
    table = _plain()
    data = write_splat(table)
    assert len(data) == 32 * len(table)
    back = read_splat(data, "x/cap/point_cloud.splat")
    np.testing.assert_array_equal(back[gt.POSITION].to_numpy(), table[gt.POSITION].to_numpy())
    np.testing.assert_allclose(back[gt.SCALE].to_numpy(), table[gt.SCALE].to_numpy(), rtol=0, atol=1e-6)
    rgb, back_rgb = (np.clip(gt.rgb_from_dc(t[gt.F_DC].to_numpy(np.float64)), 0, 1) for t in (table, back))
    np.testing.assert_allclose(back_rgb, rgb, rtol=0, atol=0.5 / 255 + 1e-6)  # nearest byte
    alpha, back_alpha = gt.opacity_of(table), gt.opacity_of(back)
    np.testing.assert_allclose(back_alpha, np.clip(alpha, 1e-6, 1 - 1e-6), rtol=0, atol=0.5 / 255 + 1e-6)
    dots = np.abs((back[gt.ROTATION].to_numpy() * table[gt.ROTATION].to_numpy()).sum(axis=1))
    assert dots.min() > 0.999
    first, again = (np.frombuffer(d, dtype=SPLAT_DTYPE) for d in (data, write_splat(back)))
    for name in ("xyz", "scale", "rgba"):  # what was read writes the same bytes again
        np.testing.assert_array_equal(again[name], first[name])
    # rotation bytes to within one step: the reader normalises the 8-bit quaternion, which can move a byte by 1
    assert np.abs(again["rot"].astype(int) - first["rot"].astype(int)).max() <= 1


def test_writer_refuses_a_bound_table_and_drops_higher_sh_bands(caplog):
    with pytest.raises(AvatarInputError, match=r"^a/point_cloud.ply, field 'binding': expected a global \(unbound\) table"):
        bound = random_table(5, 0, 3)
        bound.attrs[gt.ATTR_SOURCE] = "a/point_cloud.ply"
        write_splat(bound)
    table = _plain(degree=3)
    back = read_splat(write_splat(table), "x/cap/point_cloud.splat")
    assert back.attrs[gt.ATTR_SH_DEGREE] == 0 and "SH degree 0 only" in caplog.text


def test_the_dataset_saves_a_splat_path_as_splat(tmp_path):
    table = _plain()
    path = tmp_path / "cap" / "point_cloud.splat"
    AvatarPLYDataset(filepath=str(path)).save(table)
    assert path.read_bytes() == write_splat(table)
    assert len(AvatarPLYDataset(filepath=str(path)).load()) == len(table)
