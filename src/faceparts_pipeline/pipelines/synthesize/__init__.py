"""``synthesize``: writes the built-in demo avatars to ``data/01_raw/avatars/<id>/``."""

from faceparts_pipeline.pipelines.synthesize.pipeline import create_pipeline

__all__ = ["create_pipeline"]
