"""``evaluate``: the paper's transfer metrics (ID, AED, APD, FID, KID) with offline models, as Table 1."""

from faceparts_pipeline.pipelines.evaluate.pipeline import create_pipeline

__all__ = ["create_pipeline"]
