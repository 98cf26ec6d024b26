"""The evaluate pipeline: plan -> render -> read faces -> score frames -> Table 1."""

from __future__ import annotations

from functools import partial, update_wrapper

from kedro.pipeline import Pipeline, node

from faceparts_pipeline.avatar_inputs import avatar_inputs
from faceparts_pipeline.pipelines.evaluate import nodes


def _bind(func, avatar_ids: list[str]):
    return update_wrapper(partial(func, avatar_ids=avatar_ids), func)


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """The paper's transfer evaluation over ``avatar_ids`` (their segments come from the segment pipeline)."""
    return Pipeline(
        [
            node(
                _bind(nodes.plan_evaluation, avatar_ids),
                ["params:evaluate", *[f"{a}.segments" for a in avatar_ids], *[f"{a}.rig" for a in avatar_ids]],
                "evaluation_plan",
                name="plan_evaluation",
            ),
            node(
                _bind(nodes.render_evaluation, avatar_ids),
                ["evaluation_plan", "params:evaluate", *avatar_inputs(avatar_ids)],
                "evaluation_renders",
                name="render_evaluation",
            ),
            node(
                nodes.read_evaluation_faces,
                ["evaluation_renders", "params:evaluate"],
                ["evaluation_readings", "evaluation_models"],
                name="read_faces",
            ),
            node(
                nodes.score_evaluation,
                ["evaluation_plan", "evaluation_readings", "evaluation_models"],
                "evaluation_frames",
                name="score_frames",
            ),
            node(
                nodes.report_evaluation,
                ["evaluation_frames", "evaluation_readings", "evaluation_plan", "evaluation_models", "params:evaluate"],
                ["evaluation_table", "evaluation_table_md", "evaluation_metrics"],
                name="report_table1",
            ),
            node(
                nodes.draw_evaluation,
                ["evaluation_plan", "evaluation_renders", "evaluation_frames"],
                "evaluation_sheet",
                name="draw_evaluation",
            ),
        ]
    )
