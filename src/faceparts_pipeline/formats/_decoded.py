"""What the decoders of quantised 3DGS formats (``.splat``, SuperSplat's compressed PLY) share: opacity and the table."""

from __future__ import annotations

import numpy as np
import pandas as pd

from faceparts_pipeline import gaussian_table as gt
from faceparts_pipeline.errors import AvatarInputError

_EPS = 1e-6  # an 8-bit alpha of 0 or 255 is clipped this far inside (0, 1) before its logit


def logit(alpha: np.ndarray) -> np.ndarray:
    """The opacity logit 3DGS stores for a decoded alpha in [0, 1]."""
    alpha = np.clip(alpha, _EPS, 1 - _EPS)
    return np.log(alpha / (1 - alpha))


def decoded_table(columns: dict[str, np.ndarray], data: bytes, source: str, avatar_id: str | None, degree: int) -> pd.DataFrame:
    """Decoded columns as the Gaussian table (float32, missing normals zero), refusing non-finite values by name."""
    for name in gt.float_columns(degree):
        columns.setdefault(name, np.zeros(len(columns[gt.POSITION[0]]), dtype=np.float32))
        values = columns[name] = np.asarray(columns[name], dtype=np.float32)
        if not np.isfinite(values).all():
            raise AvatarInputError(source, name, "expected finite values after decoding")
    return gt.table_from_file(columns, data, source, avatar_id, degree)
