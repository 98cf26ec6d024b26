"""``swap``: transplant segments from source avatars onto targets, animated with the target's rig."""

from faceparts_pipeline.pipelines.swap.pipeline import create_pipeline

__all__ = ["create_pipeline"]
