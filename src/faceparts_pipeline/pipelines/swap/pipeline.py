"""The swap pipeline: plan, then one part per source avatar, then every transfer onto each target."""

from __future__ import annotations

from kedro.pipeline import Pipeline, node

from faceparts_pipeline.pipelines.bind import bind
from faceparts_pipeline.pipelines.swap import nodes
from faceparts_pipeline.swap.plan import plan_transfers

SOURCE_INPUTS = ("point_cloud", "rig", "regions", "segments", "segment_gaussians")
OUTPUTS = (
    "swap_point_clouds",
    "swap_rigs",
    "swap_global_plys",
    "swap_changes",
    "swap_checks",
    "swap_sheets",
    "swap_animations",
    "swap_lam_archives",
)


def create_pipeline(avatar_ids: list[str]) -> Pipeline:
    """Transfers named in ``params:swap`` (or on the command line) among ``avatar_ids``, in one run.

    ``<avatar>.swap_part`` (in memory: passed from task to task on a cluster) carries what the
    transfers from an avatar need of it; ``<avatar>.transfer_onto`` loads that avatar and the parts.
    """
    steps = [node(bind(plan_transfers, avatar_ids=avatar_ids), "params:swap", "swap_plan", name="plan_transfers")]
    for avatar in avatar_ids:
        steps.append(
            node(
                bind(nodes.prepare_source, avatar=avatar),
                ["swap_plan", *[f"{avatar}.{d}" for d in SOURCE_INPUTS], "params:render"],
                f"{avatar}.swap_part",
                name="prepare_source",
                namespace=f"swap.{avatar}",
            )
        )
    for avatar in avatar_ids:
        sources = [a for a in avatar_ids if a != avatar]
        steps.append(
            node(
                bind(nodes.transfer_onto, avatar=avatar, sources=sources),
                [
                    "swap_plan",
                    "params:segment.semantic",
                    "params:render",
                    *[f"{avatar}.{d}" for d in ("point_cloud", "rig", "regions", "lam_source")],
                    *[f"{a}.swap_part" for a in sources],
                ],
                [f"{avatar}.{o}" for o in OUTPUTS],
                name="transfer_onto",
                namespace=f"swap.{avatar}",
            )
        )
    return Pipeline(steps)
