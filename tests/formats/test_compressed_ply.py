"""SuperSplat / PlayCanvas compressed ``.ply``: encoded here by splat-transform's layout, read back as the same table."""

from __future__ import annotations

import io

import numpy as np
import pytest
from plyfile import PlyData, PlyElement

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.datasets import AvatarPLYDataset
from tests.formats.test_splat import _plain


def _pack_111011(t: np.ndarray) -> np.ndarray:
    q = np.round(t * [2047, 1023, 2047]).astype(np.uint32)
    return (q[:, 0] << 21) | (q[:, 1] << 11) | q[:, 2]


def _encode_compressed(table, degree: int) -> bytes:  # PlayCanvas splat-transform's layout
    n = len(table)
    chunks = -(-n // 256)
    xyz, scale = table[gt.POSITION].to_numpy(np.float64), table[gt.SCALE].to_numpy(np.float64)
    cols = ["min_x", "min_y", "min_z", "max_x", "max_y", "max_z", "min_scale_x", "min_scale_y", "min_scale_z",
            "max_scale_x", "max_scale_y", "max_scale_z"]  # fmt: skip
    chunk = np.zeros(chunks, dtype=[(c, "<f4") for c in cols])
    packed = np.zeros(n, dtype=[(c, "<u4") for c in ("packed_position", "packed_rotation", "packed_scale", "packed_color")])
    for c in range(chunks):
        rows = slice(c * 256, (c + 1) * 256)
        for values, prefix, key in ((xyz, "", "packed_position"), (scale, "scale_", "packed_scale")):
            lo, hi = values[rows].min(0), values[rows].max(0)
            for i, axis in enumerate("xyz"):
                chunk[f"min_{prefix}{axis}"][c], chunk[f"max_{prefix}{axis}"][c] = lo[i], hi[i]
            packed[key][rows] = _pack_111011((values[rows] - lo) / np.maximum(hi - lo, 1e-12))
    rgb = np.clip(0.5 + gt.SH_C0 * table[gt.F_DC].to_numpy(np.float64), 0, 1)
    alpha = 1 / (1 + np.exp(-table[gt.OPACITY].to_numpy(np.float64)))
    c8 = np.round(np.c_[rgb, alpha] * 255).astype(np.uint32)
    packed["packed_color"] = (c8[:, 0] << 24) | (c8[:, 1] << 16) | (c8[:, 2] << 8) | c8[:, 3]
    q = table[gt.ROTATION].to_numpy(np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    largest = np.abs(q).argmax(1)
    q = q * np.sign(q[np.arange(n), largest])[:, None]
    word = largest.astype(np.uint32) << 30
    for slot, shift in enumerate((20, 10, 0)):
        other = np.array([[i for i in range(4) if i != k][slot] for k in largest])
        v = q[np.arange(n), other] * (np.sqrt(2) * 0.5) + 0.5
        word |= np.round(np.clip(v, 0, 1) * 1023).astype(np.uint32) << shift
    packed["packed_rotation"] = word
    elements = [PlyElement.describe(chunk, "chunk"), PlyElement.describe(packed, "vertex")]
    if degree:
        rest = [c for c in table.columns if c.startswith("f_rest_")]
        sh = np.zeros(n, dtype=[(c, "u1") for c in rest])
        for c in rest:
            sh[c] = np.clip(np.round((table[c].to_numpy() / 8 + 0.5) * 256 - 0.5), 0, 255)
        elements.append(PlyElement.describe(sh, "sh"))
    buffer = io.BytesIO()
    PlyData(elements).write(buffer)
    return buffer.getvalue()


@pytest.mark.parametrize("degree", [0, 3])
def test_supersplat_compressed_ply_reads_as_the_same_table(tmp_path, degree):
    table = _plain(degree=degree)
    path = tmp_path / "cap" / "point_cloud.ply"
    path.parent.mkdir()
    path.write_bytes(_encode_compressed(table, degree))
    back = AvatarPLYDataset(filepath=str(path)).load()
    assert back.attrs[gt.ATTR_SH_DEGREE] == degree and gt.BINDING not in back.columns
    extent = np.ptp(table[gt.POSITION].to_numpy(), axis=0)
    assert (np.abs(back[gt.POSITION].to_numpy() - table[gt.POSITION].to_numpy()) <= extent / 1023 + 1e-6).all()
    sigmoid = lambda x: 1 / (1 + np.exp(-x))
    np.testing.assert_allclose(sigmoid(back[gt.OPACITY].to_numpy()), sigmoid(table[gt.OPACITY].to_numpy()), atol=0.5 / 255 + 1e-6)
    dots = np.abs((back[gt.ROTATION].to_numpy() * table[gt.ROTATION].to_numpy()).sum(axis=1))
    assert dots.min() > 0.999
    if degree:
        np.testing.assert_allclose(back["f_rest_7"].to_numpy(), np.clip(table["f_rest_7"].to_numpy(), -4, 4), atol=8 / 256)
