"""``segment``: globalize -> features -> disentangler -> labels -> DBSCAN -> segment catalog."""

from faceparts_pipeline.pipelines.segment.pipeline import create_pipeline

__all__ = ["create_pipeline"]
