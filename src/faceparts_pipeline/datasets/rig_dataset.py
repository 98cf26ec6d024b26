"""``RigDataset``: a rig archive (``rig.npz``) as a :class:`faceparts_pipeline.rig.Rig`."""

from __future__ import annotations

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.rig import Rig, rig_from_bytes, rig_to_bytes


class RigDataset(BinaryFileDataset[Rig]):
    """Loads and saves a :class:`Rig` (faces, vertices per timestep, named regions).

    Example catalog entry::

        "{avatar}.rig":
          type: faceparts_pipeline.datasets.RigDataset
          filepath: data/01_raw/avatars/{avatar}/rig.npz
    """

    def _decode(self, data: bytes, source: str) -> Rig:
        return rig_from_bytes(data, source)

    def _encode(self, data: Rig) -> bytes:
        return rig_to_bytes(data)
