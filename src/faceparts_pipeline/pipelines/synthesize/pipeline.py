"""One namespaced ``synthesize`` node per demo avatar."""

from __future__ import annotations

from functools import partial, update_wrapper

from kedro.pipeline import Pipeline, node, pipeline

from faceparts_pipeline.pipelines.synthesize.nodes import synthesize_demo_avatar


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """Writes ``{avatar}.point_cloud``, ``{avatar}.rig`` and ``{avatar}.ground_truth`` for each id."""
    pipes = []
    for index, avatar_id in enumerate(avatar_ids):
        func = update_wrapper(partial(synthesize_demo_avatar, avatar_id=avatar_id, index=index), synthesize_demo_avatar)
        template = Pipeline(
            [node(func, inputs="params:synthesize", outputs=["point_cloud", "rig", "ground_truth"], name="synthesize_avatar")]
        )
        pipes.append(pipeline(template, namespace=avatar_id, parameters={"params:synthesize"}))
    return sum(pipes, Pipeline([]))
