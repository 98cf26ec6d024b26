"""Project pipelines."""

from __future__ import annotations

from kedro.pipeline import Pipeline

from faceparts_pipeline.evaluate.protocol import resolve_settings
from faceparts_pipeline.pipelines import evaluate, segment, swap, sweep, synthesize, testbed
from faceparts_pipeline.project_config import configured_avatar_ids, data_exists, data_root, demo_avatar_ids, load_parameters
from faceparts_pipeline.segment.sweep_grid import sweep_settings
from faceparts_pipeline.testbed.settings import testbed_settings


def register_pipelines() -> dict[str, Pipeline]:
    """Register the project's pipelines; the default runs the demo end to end."""
    params = load_parameters()
    demo = demo_avatar_ids(params)
    avatars = configured_avatar_ids(params)
    root = data_root()

    def has_truth(avatar: str) -> bool:
        return data_exists(root, f"01_raw/avatars/{avatar}/ground_truth.parquet")

    # demo avatars get their ground truth from synthesize; other avatars are scored if they ship one
    scored = {a for a in avatars if a in demo or has_truth(a)}
    synth = synthesize.create_pipeline(demo)
    seg = segment.create_pipeline(avatars, scored)
    transfer = swap.create_pipeline(avatars)
    swept = sweep_settings(params.get("sweep")).avatars or avatars
    grid = sweep.create_pipeline(list(swept), scored | {a for a in swept if has_truth(a)})
    evaluated = resolve_settings(params.get("evaluate")).avatars or avatars
    scoring = evaluate.create_pipeline(list(evaluated))
    bed = testbed_settings(params.get("testbed"))
    grown = testbed.create_pipeline(list(bed.heads or demo), list(bed.variants))
    return {
        "__default__": synth + seg + transfer + scoring,
        "synthesize": synth,
        "segment": seg,
        "swap": transfer,
        "sweep": grid,
        "evaluate": scoring,
        "testbed": grown,
    }
