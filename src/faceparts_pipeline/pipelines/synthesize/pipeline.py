"""One namespaced ``synthesize`` node per demo avatar."""

from __future__ import annotations

from kedro.pipeline import Pipeline, node, pipeline

from faceparts_pipeline.pipelines.bind import bind
from faceparts_pipeline.pipelines.synthesize.nodes import draw_demo_avatar, synthesize_demo_avatar


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """Writes each avatar's point cloud, rig and ground truth, then its pictures."""
    pipes = []
    for index, avatar_id in enumerate(avatar_ids):
        func = bind(synthesize_demo_avatar, avatar_id=avatar_id, index=index)
        template = Pipeline(
            [
                node(func, inputs="params:synthesize", outputs=["point_cloud", "rig", "ground_truth"], name="synthesize_avatar"),
                node(
                    draw_demo_avatar,
                    inputs=["point_cloud", "rig", "ground_truth", "params:render"],
                    outputs=["contact_sheet", "part_sheet", "animation"],
                    name="draw_avatar",
                ),
            ]
        )
        pipes.append(pipeline(template, namespace=avatar_id, parameters={"params:synthesize", "params:render"}))
    return sum(pipes, Pipeline([]))
