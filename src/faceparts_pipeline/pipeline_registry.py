"""Project pipelines."""

from __future__ import annotations

from kedro.pipeline import Pipeline

from faceparts_pipeline.pipelines import evaluate, segment, swap, sweep, synthesize, testbed
from faceparts_pipeline.project_config import configured_avatar_ids, data_exists, data_root, demo_avatar_ids, load_parameters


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
    swept = (params.get("sweep") or {}).get("avatars") or avatars
    grid = sweep.create_pipeline(list(swept), scored | {a for a in swept if has_truth(a)})
    evaluated = (params.get("evaluate") or {}).get("avatars") or avatars
    scoring = evaluate.create_pipeline(list(evaluated))
    bed = params.get("testbed") or {}
    grown = testbed.create_pipeline(list(bed.get("heads") or demo), list(bed.get("variants") or []))
    return {
        "__default__": synth + seg + transfer + scoring,
        "synthesize": synth,
        "segment": seg,
        "swap": transfer,
        "sweep": grid,
        "evaluate": scoring,
        "testbed": grown,
    }
