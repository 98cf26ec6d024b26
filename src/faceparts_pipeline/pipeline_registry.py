"""Project pipelines."""

from __future__ import annotations

from pathlib import Path

from kedro.pipeline import Pipeline

from faceparts_pipeline.pipelines import evaluate, segment, swap, sweep, synthesize
from faceparts_pipeline.project_config import configured_avatar_ids, demo_avatar_ids, load_parameters, project_path


def register_pipelines() -> dict[str, Pipeline]:
    """Register the project's pipelines; the default runs the demo end to end."""
    params = load_parameters()
    demo = demo_avatar_ids(params)
    avatars = configured_avatar_ids(params)
    raw = Path(project_path()) / "data" / "01_raw" / "avatars"
    # demo avatars get their ground truth from synthesize; other avatars are scored if they ship one
    scored = {a for a in avatars if a in demo or (raw / a / "ground_truth.parquet").exists()}
    synth = synthesize.create_pipeline(demo)
    seg = segment.create_pipeline(avatars, scored)
    transfer = swap.create_pipeline(avatars)
    swept = (params.get("sweep") or {}).get("avatars") or avatars
    grid = sweep.create_pipeline(list(swept), scored | {a for a in swept if (raw / a / "ground_truth.parquet").exists()})
    evaluated = (params.get("evaluate") or {}).get("avatars") or avatars
    scoring = evaluate.create_pipeline(list(evaluated))
    return {
        "__default__": synth + seg + transfer + scoring,
        "synthesize": synth,
        "segment": seg,
        "swap": transfer,
        "sweep": grid,
        "evaluate": scoring,
    }
