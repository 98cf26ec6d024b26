"""The swap pipeline: plan, transfer, draw."""

from __future__ import annotations

from functools import partial, update_wrapper

from kedro.pipeline import Pipeline, node

from faceparts_pipeline.avatar_inputs import avatar_inputs
from faceparts_pipeline.pipelines.swap import nodes


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """Transfers named in ``params:swap`` (or on the command line) among ``avatar_ids``, in one run."""
    avatars = avatar_inputs(avatar_ids)
    run = update_wrapper(partial(nodes.run_transfers, avatar_ids=avatar_ids), nodes.run_transfers)
    draw = update_wrapper(partial(nodes.draw_transfers, avatar_ids=avatar_ids), nodes.draw_transfers)
    return Pipeline(
        [
            node(nodes.plan_transfers, "params:swap", "swap_plan", name="plan_transfers"),
            node(
                run,
                ["swap_plan", "params:segment.semantic", *avatars],
                ["swap_point_clouds", "swap_rigs", "swap_global_plys", "swap_changes", "swap_checks"],
                name="run_transfers",
            ),
            node(
                draw,
                ["swap_plan", "swap_point_clouds", "swap_rigs", "params:render", *avatars],
                ["swap_sheets", "swap_animations"],
                name="draw_transfers",
            ),
        ]
    )
