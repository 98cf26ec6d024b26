"""A partitioned folder that may hold nothing (one task's share of a set that is written per task)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from kedro.io.core import DatasetError
from kedro_datasets.partitions import PartitionedDataset


class MaybeEmptyPartitionedDataset(PartitionedDataset):
    """``PartitionedDataset`` whose load gives ``{}`` for a missing or empty folder instead of failing.

    Evaluate writes its renders per target avatar; a target with nothing to render (a plain 3DGS
    capture, left out of the protocol) leaves no folder, and its readings node then reads nothing.
    """

    def load(self) -> dict[str, Callable[[], Any]]:
        try:
            return super().load()
        except DatasetError as exc:
            if "No partitions found" in str(exc):
                return {}
            raise
