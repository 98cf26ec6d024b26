"""What a transfer needs of its *source* avatar, small enough to send to every target's task.

Swap and evaluate run one unit per target avatar (on a cluster, one task each); a target's unit
must not load every source's whole avatar. A source contributes only its chosen segments' Gaussians
(triangle-local, bound) and a *neutral rig*: its faces (the topology check) and the vertices of its
neutral timestep (the hair transplant reshapes the target towards them). Both pipelines build
their per-source parts with these helpers.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from faceparts_pipeline.rig import Rig
from faceparts_pipeline.segment.catalog import segments_table


def neutral_rig(rig: Rig | None) -> Rig | None:
    """The rig cut to its neutral timestep (one frame, no regions); ``None`` for a plain 3DGS capture.

    :func:`faceparts_pipeline.swap.transfer.check_topology` and ``transplant_rig`` read nothing else of a source rig.
    """
    if rig is None:
        return None
    t = rig.neutral_timestep
    return Rig(faces=rig.faces, vertices=np.ascontiguousarray(rig.vertices[t : t + 1]), regions={}, neutral_timestep=0)


def chosen_gaussians(segment_gaussians: pd.DataFrame, segment_ids: list[str], source: str) -> pd.DataFrame:
    """The Gaussians of ``segment_ids`` of avatar ``source``, one table (what is merged into a target)."""
    return segments_table(segment_gaussians, list(segment_ids), source)
