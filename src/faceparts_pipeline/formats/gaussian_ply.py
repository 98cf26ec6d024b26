"""GaussianAvatars / 3DGS ``point_cloud.ply`` <-> Gaussian table, bit-exact both ways; SuperSplat's compressed PLY read.

plyfile does the PLY parsing; this module checks that the file holds what a Gaussian avatar
must (docs/architecture.md, "Avatar representation") and names the file and property when it does not. For the common case (binary
little-endian, scalar properties only: every GaussianAvatars / 3DGS export) plyfile parses the header
and the records are a zero-copy ``np.frombuffer`` view of the bytes after it, at memory speed;
``PlyData.read`` on an in-memory stream would otherwise take plyfile's element-by-element path
(~6 s for 50k Gaussians). ASCII, big-endian, list properties and anything the view cannot cover
(a truncated file) go through plyfile whole, so its checks and errors are unchanged.

SuperSplat / PlayCanvas compressed PLYs (positions, scales, colours quantised per 256-splat chunk) are
decoded into the same table. No maintained Python package reads them, so the decoder is written here
from PlayCanvas splat-transform's decompressor; splat-transform (JavaScript) is what writes them.
"""

from __future__ import annotations

import io
import logging
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from plyfile import PlyData, PlyElement, PlyListProperty

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.formats._decoded import decoded_table, logit

log = logging.getLogger(__name__)
BINDING_PROPERTY = "binding_0"
QUATERNION_TOLERANCE = 1e-6  # |q| further than this from 1 is normalised on read (float32 eps ~ 1.2e-7)
_MAX_EXACT_FLOAT_INT = 2**24  # float32 holds every integer below this exactly
_REQUIRED = [*gt.POSITION, *gt.F_DC, gt.OPACITY, *gt.SCALE, *gt.ROTATION]
_REST = re.compile(r"^f_rest_(\d+)$")
CHUNK_SIZE = 256  # compressed PLY: splats per quantisation chunk
CHUNK_BOUNDS = ["min_x", "min_y", "min_z", "max_x", "max_y", "max_z"]
CHUNK_SCALES = ["min_scale_x", "min_scale_y", "min_scale_z", "max_scale_x", "max_scale_y", "max_scale_z"]
CHUNK_COLOURS = ["min_r", "min_g", "min_b", "max_r", "max_g", "max_b"]
PACKED = ["packed_position", "packed_rotation", "packed_scale", "packed_color"]


def read_gaussian_ply(data: bytes, source: str | Path, avatar_id: str | None = None) -> pd.DataFrame:
    """Parse PLY bytes into a validated Gaussian table; ``source`` names the file in errors."""
    source = str(source)
    ply = read_ply(data, source)
    if is_compressed_ply(ply):  # SuperSplat / PlayCanvas compressed PLY: decoded to the same table
        return read_compressed_ply(ply, data, source, avatar_id)
    try:
        vertex = ply["vertex"]
    except KeyError as exc:
        raise AvatarInputError(source, "vertex", "expected a 'vertex' element holding the Gaussians") from exc
    array = vertex.data
    names = list(array.dtype.names or ())
    for name in _REQUIRED:
        if name not in names:
            raise AvatarInputError(source, name, "missing property (a Gaussian PLY needs x y z f_dc_* opacity scale_* rot_*)")
    rest_ids = sorted(int(m.group(1)) for n in names if (m := _REST.match(n)))
    degree = gt.sh_degree_from_rest(len(rest_ids), source)
    if rest_ids != list(range(len(rest_ids))):
        raise AvatarInputError(source, "f_rest_*", f"expected f_rest_0..f_rest_{len(rest_ids) - 1} without gaps")
    known = set(gt.float_columns(degree)) | {BINDING_PROPERTY}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise AvatarInputError(source, unknown[0], f"unexpected property; a Gaussian PLY has only {sorted(known)}")

    columns: dict[str, np.ndarray] = {}
    for name in gt.float_columns(degree):
        if name not in names:  # normals are optional (some exporters drop them); they are zeros
            columns[name] = np.zeros(len(array), dtype=np.float32)
            continue
        values = array[name]
        if values.dtype.kind != "f" or values.dtype.itemsize != 4:
            raise AvatarInputError(source, name, f"expected float32, found {values.dtype}")
        _check_finite(values, source, name)
        columns[name] = values.astype(np.float32, copy=False)
    _normalise_quaternions(columns, source)
    if BINDING_PROPERTY in names:
        columns[gt.BINDING] = _binding(array[BINDING_PROPERTY], source)
    return gt.table_from_file(columns, data, source, avatar_id, degree)


def read_ply(data: bytes, source: str | Path) -> PlyData:
    """PLY bytes as a ``PlyData``: a zero-copy view where the layout allows (module docstring), else plyfile's reader."""
    try:
        fast = _binary_view(data)
        return fast if fast is not None else PlyData.read(io.BytesIO(data))
    except Exception as exc:  # plyfile raises several types for malformed or truncated files
        raise AvatarInputError(
            str(source), _failed_field(exc), f"expected a readable PLY file ({type(exc).__name__}: {exc})"
        ) from exc


def _binary_view(data: bytes) -> PlyData | None:
    """Binary little-endian PLY of scalar properties: header by plyfile, records viewed in place; else None."""
    stream = io.BytesIO(data)
    ply = PlyData._parse_header(stream)  # plyfile's own header parser (what PlyData.read runs first)
    if ply.text or ply.byte_order not in ("<", "=") or (ply.byte_order == "=" and sys.byteorder != "little"):
        return None
    offset = stream.tell()
    layouts = []
    for element in ply.elements:
        if any(isinstance(p, PlyListProperty) for p in element.properties):
            return None
        dtype = element.dtype("<")
        if element.count * dtype.itemsize > len(data) - offset:
            return None  # truncated: plyfile reports where
        layouts.append((element, dtype, offset))
        offset += element.count * dtype.itemsize
    for element, dtype, start in layouts:
        element.data = np.frombuffer(data, dtype=dtype, count=element.count, offset=start)
    return ply


def write_gaussian_ply(table: pd.DataFrame) -> bytes:
    """Serialise a Gaussian table as a binary little-endian PLY in GaussianAvatars property order."""
    gt.validate_table(table)
    degree = gt.sh_degree_of(table)
    names = gt.float_columns(degree)
    has_binding = gt.BINDING in table.columns
    dtype = [(n, "<f4") for n in names] + ([(BINDING_PROPERTY, "<f4")] if has_binding else [])
    out = np.empty(len(table), dtype=dtype)
    for name in names:
        out[name] = table[name].to_numpy(dtype=np.float32)
    if has_binding:
        binding = table[gt.BINDING].to_numpy()
        if len(binding) and binding.max() >= _MAX_EXACT_FLOAT_INT:
            raise AvatarInputError(table.attrs.get(gt.ATTR_SOURCE), gt.BINDING, "face index too large for float32 binding_0")
        out[BINDING_PROPERTY] = binding.astype(np.float32)
    buffer = io.BytesIO()
    PlyData([PlyElement.describe(out, "vertex")], text=False, byte_order="<").write(buffer)
    return buffer.getvalue()


def _failed_field(exc: Exception) -> str:
    """The part of the PLY that plyfile could not read: a property, the vertex element, or the header."""
    prop, element = getattr(exc, "prop", None), getattr(exc, "element", None)
    if prop is not None:
        return getattr(prop, "name", str(prop))
    if element is not None:
        return getattr(element, "name", str(element))
    return "header"


def _check_finite(values: np.ndarray, source: str, name: str) -> None:
    bad = ~np.isfinite(values)
    if bad.any():
        raise AvatarInputError(
            source, name, f"expected finite values, found {int(bad.sum())} NaN/inf (first at vertex {int(np.argmax(bad))})"
        )


def _normalise_quaternions(columns: dict[str, np.ndarray], source: str) -> None:
    """Unit rotations in place: real files store them unnormalised (3DGS normalises when rendering).

    Quaternions already unit to float32 precision are left bit-for-bit, so a file this project
    wrote reads back exactly; zero-length ones cannot be a rotation and are refused.
    """
    quats = np.stack([columns[c] for c in gt.ROTATION], axis=1).astype(np.float64)
    norms = np.linalg.norm(quats, axis=1)
    zero = norms < 1e-12
    if zero.any():
        raise AvatarInputError(
            source,
            "rot_0..rot_3",
            f"expected non-zero quaternions, found {int(zero.sum())} of length 0 (first at vertex {int(np.argmax(zero))})",
        )
    off = np.abs(norms - 1.0) > QUATERNION_TOLERANCE
    if off.any():
        unit = (quats[off] / norms[off, None]).astype(np.float32)
        for i, name in enumerate(gt.ROTATION):
            column = columns[name].copy()
            column[off] = unit[:, i]
            columns[name] = column
        log.info("%s: normalised %d of %d rotation quaternions", source, int(off.sum()), len(norms))


def _binding(values: np.ndarray, source: str) -> np.ndarray:
    if values.dtype.kind not in "fiu":
        raise AvatarInputError(source, BINDING_PROPERTY, f"expected a numeric face index, found {values.dtype}")
    if values.dtype.kind == "f":
        _check_finite(values, source, BINDING_PROPERTY)
    as_int = values.astype(np.int64)
    if values.dtype.kind == "f" and not np.array_equal(as_int, values):
        first = int(np.argmax(as_int != values))
        raise AvatarInputError(source, BINDING_PROPERTY, f"expected whole face indices, found {values[first]} at vertex {first}")
    if len(as_int) and (as_int.min() < 0 or as_int.max() >= _MAX_EXACT_FLOAT_INT):
        first = int(np.argmax((as_int < 0) | (as_int >= _MAX_EXACT_FLOAT_INT)))
        raise AvatarInputError(
            source, BINDING_PROPERTY, f"expected face indices in 0..2^24, found {as_int[first]} at vertex {first}"
        )
    return as_int.astype(np.int32)


def read_binding_max(data: bytes, source: str | Path) -> int | None:
    """The largest face index a PLY binds to (None for plain 3DGS): to tell whether the rig needs teeth.

    Reads the header and the ``binding_0`` column only (checked as the full reader checks it); the
    other properties are left to the point cloud's own dataset.
    """
    ply = read_ply(data, source)
    try:
        vertex = ply["vertex"]
    except KeyError as exc:
        raise AvatarInputError(str(source), "vertex", "expected a 'vertex' element holding the Gaussians") from exc
    names = vertex.data.dtype.names or ()
    if BINDING_PROPERTY not in names or not len(vertex.data):
        return None
    return int(_binding(vertex.data[BINDING_PROPERTY], str(source)).max())


# --- SuperSplat / PlayCanvas compressed PLY (read only: PlayCanvas splat-transform writes it) -------------


def is_compressed_ply(ply) -> bool:
    """A PlayCanvas compressed PLY: a ``chunk`` element and packed uint32 vertex properties."""
    names = {e.name for e in ply.elements}
    return "chunk" in names and "vertex" in names and set(PACKED) <= set(ply["vertex"].data.dtype.names or ())


def _unorm(values: np.ndarray, shift: int, bits: int) -> np.ndarray:
    mask = (1 << bits) - 1
    return ((values >> np.uint32(shift)) & np.uint32(mask)).astype(np.float64) / mask


def _unpack_111011(values: np.ndarray) -> np.ndarray:
    return np.stack([_unorm(values, 21, 11), _unorm(values, 11, 10), _unorm(values, 0, 11)], axis=1)


def _unpack_rotation(values: np.ndarray) -> np.ndarray:
    """Smallest-three encoding: 2 bits name the largest component, 10 bits each for the others."""
    norm = np.sqrt(2.0)  # the other three lie in [-1/sqrt2, 1/sqrt2]
    abc = np.stack([(_unorm(values, s, 10) - 0.5) * norm for s in (20, 10, 0)], axis=1)
    largest = np.sqrt(np.maximum(0.0, 1.0 - (abc**2).sum(axis=1)))
    which = (values >> np.uint32(30)).astype(np.int64)
    out = np.empty((len(values), 4))
    for k in range(4):
        rows = which == k
        others = [i for i in range(4) if i != k]
        out[np.ix_(rows, others)] = abc[rows]
        out[rows, k] = largest[rows]
    return out


def read_compressed_ply(ply, data: bytes, source: str | Path, avatar_id: str | None = None) -> pd.DataFrame:
    """SuperSplat's compressed PLY (positions, scales, colours quantised per 256-splat chunk)."""
    source = str(source)
    chunk, vertex = ply["chunk"].data, ply["vertex"].data
    for name in CHUNK_BOUNDS + CHUNK_SCALES:
        if name not in (chunk.dtype.names or ()):
            raise AvatarInputError(source, name, "missing chunk property of a compressed PLY")
    for name in PACKED:
        if vertex.dtype[name] != np.dtype("uint32"):
            raise AvatarInputError(source, name, f"expected uint32, found {vertex.dtype[name]}")
    n = len(vertex)
    if len(chunk) != -(-n // CHUNK_SIZE):
        raise AvatarInputError(source, "chunk", f"expected {-(-n // CHUNK_SIZE)} chunks for {n} splats, found {len(chunk)}")
    ci = np.arange(n) // CHUNK_SIZE

    def lerp(lo: str, hi: str, t: np.ndarray) -> np.ndarray:
        return chunk[lo][ci].astype(np.float64) * (1 - t) + chunk[hi][ci].astype(np.float64) * t

    pos, scale = _unpack_111011(vertex["packed_position"]), _unpack_111011(vertex["packed_scale"])
    colour = np.stack([_unorm(vertex["packed_color"], s, 8) for s in (24, 16, 8, 0)], axis=1)
    has_colours = set(CHUNK_COLOURS) <= set(chunk.dtype.names)
    columns = {}
    for i, axis in enumerate("xyz"):
        columns[gt.POSITION[i]] = lerp(f"min_{axis}", f"max_{axis}", pos[:, i])
        columns[gt.SCALE[i]] = lerp(f"min_scale_{axis}", f"max_scale_{axis}", scale[:, i])
    for i, c in enumerate("rgb"):
        value = lerp(f"min_{c}", f"max_{c}", colour[:, i]) if has_colours else colour[:, i]
        columns[gt.F_DC[i]] = gt.dc_from_rgb(value)
    columns[gt.OPACITY] = logit(colour[:, 3])
    rot = _unpack_rotation(vertex["packed_rotation"])
    columns.update({name: rot[:, i] for i, name in enumerate(gt.ROTATION)})
    degree = 0
    if "sh" in {e.name for e in ply.elements}:
        sh = ply["sh"].data
        rest = [name for name in sh.dtype.names if name.startswith("f_rest_")]
        degree = gt.sh_degree_from_rest(len(rest), source)
        if len(sh) != n:
            raise AvatarInputError(source, "sh", f"expected {n} rows, one per splat, found {len(sh)}")
        for name in rest:
            q = sh[name].astype(np.float64)
            unit = np.where(q == 0, 0.0, np.where(q == 255, 1.0, (q + 0.5) / 256))
            columns[name] = (unit - 0.5) * 8
    return decoded_table(columns, data, source, avatar_id, degree)
