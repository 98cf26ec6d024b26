"""Kedro runners for this project: :class:`DaskRunner` runs the pipelines on a Dask cluster."""

from faceparts_pipeline.runners.dask_runner import DaskRunner, NodeFailedError

__all__ = ["DaskRunner", "NodeFailedError"]
