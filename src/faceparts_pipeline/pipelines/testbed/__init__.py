"""``testbed``: facial-hair styles grown on heads, written as avatars with truth under ``data/01_raw/avatars/``."""

from faceparts_pipeline.pipelines.testbed.pipeline import create_pipeline

__all__ = ["create_pipeline"]
