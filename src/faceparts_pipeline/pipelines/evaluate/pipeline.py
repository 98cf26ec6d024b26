"""The evaluate pipeline: plan -> per source a part, per target renders and face readings -> Table 1.

The map step is one unit per target avatar (its originals and every edit of it, rendered and read
by the face models: on a cluster, tasks that run side by side); the reduce step scores the frames,
writes Table 1 and the picture from every target's readings.
"""

from __future__ import annotations

from kedro.pipeline import Pipeline, node

from faceparts_pipeline.pipelines.bind import bind
from faceparts_pipeline.pipelines.evaluate import nodes


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """The paper's transfer evaluation over ``avatar_ids`` (their segments come from the segment pipeline)."""
    steps = [
        node(
            bind(nodes.plan_evaluation, avatar_ids=avatar_ids),
            ["params:evaluate", *[f"{a}.segments" for a in avatar_ids], *[f"{a}.rig" for a in avatar_ids]],
            "evaluation_plan",
            name="plan_evaluation",
        )
    ]
    for avatar in avatar_ids:
        steps.append(
            node(
                bind(nodes.prepare_source, avatar=avatar),
                ["evaluation_plan", f"{avatar}.rig", f"{avatar}.segment_gaussians"],
                f"{avatar}.evaluation_part",
                name="prepare_evaluation_source",
                namespace=f"evaluate.{avatar}",
            )
        )
    for avatar in avatar_ids:
        sources = [a for a in avatar_ids if a != avatar]
        steps += [
            node(
                bind(nodes.render_target, avatar=avatar, sources=sources),
                [
                    "evaluation_plan",
                    "params:evaluate",
                    f"{avatar}.point_cloud",
                    f"{avatar}.rig",
                    *[f"{a}.evaluation_part" for a in sources],
                ],
                f"{avatar}.evaluation_renders",
                name="render_evaluation",
                namespace=f"evaluate.{avatar}",
            ),
            node(
                nodes.read_evaluation_faces,
                [f"{avatar}.evaluation_renders", "params:evaluate"],
                [f"{avatar}.evaluation_readings", f"{avatar}.evaluation_models"],
                name="read_faces",
                namespace=f"evaluate.{avatar}",
            ),
        ]
    steps += [
        node(
            nodes.gather_readings,
            [*[f"{a}.evaluation_readings" for a in avatar_ids], *[f"{a}.evaluation_models" for a in avatar_ids]],
            ["evaluation_readings", "evaluation_models"],
            name="gather_readings",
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
            ["evaluation_plan", "evaluation_frames", *[f"{a}.evaluation_renders" for a in avatar_ids]],
            "evaluation_sheet",
            name="draw_evaluation",
        ),
    ]
    return Pipeline(steps)
