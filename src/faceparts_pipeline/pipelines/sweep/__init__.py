"""``sweep``: the segment pipeline over a grid of bottleneck sizes k and DBSCAN eps, in MLflow."""

from faceparts_pipeline.pipelines.sweep.pipeline import create_pipeline

__all__ = ["create_pipeline"]
