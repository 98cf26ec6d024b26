"""Project pipelines."""

from __future__ import annotations

from kedro.pipeline import Pipeline

from faceparts_pipeline.pipelines import synthesize
from faceparts_pipeline.project_config import demo_avatar_ids, load_parameters


def register_pipelines() -> dict[str, Pipeline]:
    """Register the project's pipelines; the default runs the demo end to end."""
    params = load_parameters()
    synth = synthesize.create_pipeline(demo_avatar_ids(params))
    return {"__default__": synth, "synthesize": synth}
