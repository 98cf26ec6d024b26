"""The one typed table of Gaussians that every stage reads and writes.

Columns follow the GaussianAvatars PLY (docs/architecture.md, "Avatar representation") in storage form: triangle-local (or
global, for plain 3DGS) positions, logit opacity, log scale, unnormalised w-x-y-z quaternions.
``binding`` is the parent triangle as int32 and exists only for rigged avatars. The avatar id, SH
degree and the checksum of the source file travel in ``DataFrame.attrs``, which pandas stores in
the Parquet metadata.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pandas as pd

from faceparts_pipeline.errors import AvatarInputError

SH_C0 = 0.28209479177387814
MAX_SH_DEGREE = 3
POSITION = ["x", "y", "z"]
NORMAL = ["nx", "ny", "nz"]
F_DC = ["f_dc_0", "f_dc_1", "f_dc_2"]
SCALE = ["scale_0", "scale_1", "scale_2"]
ROTATION = ["rot_0", "rot_1", "rot_2", "rot_3"]
OPACITY = "opacity"
BINDING = "binding"
# attrs keys stored with every table
ATTR_AVATAR = "avatar_id"
ATTR_SH_DEGREE = "sh_degree"
ATTR_CHECKSUM = "source_sha256"
ATTR_SOURCE = "source_file"
ATTR_FRAME = "frame"  # "local" (bound to triangles) or "global"


def num_rest_coefficients(sh_degree: int) -> int:
    """Number of ``f_rest_*`` values for an SH degree: 3 channels x ((d+1)^2 - 1)."""
    if sh_degree not in range(MAX_SH_DEGREE + 1):
        raise ValueError(f"SH degree must be 0..{MAX_SH_DEGREE}, got {sh_degree}")
    return 3 * ((sh_degree + 1) ** 2 - 1)


def sh_degree_from_rest(num_rest: int, source: str | None = None) -> int:
    """Infer the SH degree from the number of ``f_rest_*`` properties (0, 9, 24 or 45)."""
    for degree in range(MAX_SH_DEGREE + 1):
        if num_rest_coefficients(degree) == num_rest:
            return degree
    raise AvatarInputError(source, "f_rest_*", f"expected 0, 9, 24 or 45 f_rest properties, found {num_rest}")


def rest_columns(sh_degree: int) -> list[str]:
    """``f_rest_0 .. f_rest_{n-1}``, channel-major (all R, then G, then B)."""
    return [f"f_rest_{i}" for i in range(num_rest_coefficients(sh_degree))]


def float_columns(sh_degree: int) -> list[str]:
    """The float32 columns, in GaussianAvatars PLY order (binding excluded)."""
    return [*POSITION, *NORMAL, *F_DC, *rest_columns(sh_degree), OPACITY, *SCALE, *ROTATION]


def table_columns(sh_degree: int, has_binding: bool) -> list[str]:
    """All columns of a Gaussian table, in order."""
    return float_columns(sh_degree) + ([BINDING] if has_binding else [])


def sh_degree_of(table: pd.DataFrame) -> int:
    """The SH degree of a table, from its attrs or else from its columns."""
    if ATTR_SH_DEGREE in table.attrs:
        return int(table.attrs[ATTR_SH_DEGREE])
    return sh_degree_from_rest(sum(c.startswith("f_rest_") for c in table.columns))


def make_table(
    columns: dict[str, np.ndarray],
    *,
    avatar_id: str,
    sh_degree: int,
    source_sha256: str = "",
    source_file: str = "",
    frame: str = "local",
) -> pd.DataFrame:
    """Build a validated Gaussian table from arrays keyed by column name."""
    has_binding = BINDING in columns
    names = table_columns(sh_degree, has_binding)
    missing = [n for n in names if n not in columns]
    if missing:
        raise AvatarInputError(source_file or None, missing[0], f"missing column(s) {missing}")
    data = {n: np.asarray(columns[n], dtype=np.float32) for n in float_columns(sh_degree)}
    if has_binding:
        data[BINDING] = np.asarray(columns[BINDING], dtype=np.int32)
    table = pd.DataFrame(data, columns=names)
    table.attrs.update(
        {
            ATTR_AVATAR: avatar_id,
            ATTR_SH_DEGREE: int(sh_degree),
            ATTR_CHECKSUM: source_sha256,
            ATTR_SOURCE: source_file,
            ATTR_FRAME: frame,
        }
    )
    return table


def validate_table(table: pd.DataFrame, source: str | None = None) -> None:
    """Check columns, dtypes and finiteness of a Gaussian table; raise naming the bad column."""
    source = source or table.attrs.get(ATTR_SOURCE) or None
    degree = sh_degree_of(table)
    expected = table_columns(degree, BINDING in table.columns)
    if list(table.columns) != expected:
        extra = [c for c in table.columns if c not in expected]
        missing = [c for c in expected if c not in table.columns]
        field = (missing or extra or [None])[0]
        raise AvatarInputError(source, field, f"expected columns {expected}; missing {missing}, unexpected {extra}")
    for name in float_columns(degree):
        if table[name].dtype != np.float32:
            raise AvatarInputError(source, name, f"expected float32, found {table[name].dtype}")
        values = table[name].to_numpy()
        bad = ~np.isfinite(values)
        if bad.any():
            raise AvatarInputError(
                source, name, f"expected finite values, found {int(bad.sum())} NaN/inf (first at row {int(np.argmax(bad))})"
            )
    if BINDING in table.columns:
        binding = table[BINDING].to_numpy()
        if table[BINDING].dtype != np.int32:
            raise AvatarInputError(source, BINDING, f"expected int32, found {table[BINDING].dtype}")
        if len(binding) and binding.min() < 0:
            raise AvatarInputError(source, BINDING, f"expected non-negative face indices, found {int(binding.min())}")


def with_attrs(table: pd.DataFrame, like: pd.DataFrame, **overrides: object) -> pd.DataFrame:
    """Copy the attrs of ``like`` onto ``table`` (pandas drops attrs through some operations)."""
    table.attrs = {**like.attrs, **overrides}
    return table


def rgb_from_dc(f_dc: np.ndarray) -> np.ndarray:
    """Colour of SH band 0: ``0.5 + C0 * f_dc``."""
    return 0.5 + SH_C0 * np.asarray(f_dc)


def opacity_of(table: pd.DataFrame) -> np.ndarray:
    """Each Gaussian's opacity in 0..1 (the table holds its logit)."""
    return 1.0 / (1.0 + np.exp(-table[OPACITY].to_numpy(np.float64)))


def dc_from_rgb(rgb: np.ndarray) -> np.ndarray:
    """Inverse of :func:`rgb_from_dc`."""
    return (np.asarray(rgb) - 0.5) / SH_C0


def table_from_file(
    columns: dict[str, np.ndarray], data: bytes, source: str, avatar_id: str | None, sh_degree: int
) -> pd.DataFrame:
    """A table read from a file: the avatar id defaults to the file's folder, the file's checksum is kept."""
    return make_table(
        columns,
        avatar_id=avatar_id or Path(source).parent.name,
        sh_degree=sh_degree,
        source_sha256=hashlib.sha256(data).hexdigest(),
        source_file=source,
        frame="local" if BINDING in columns else "global",
    )
