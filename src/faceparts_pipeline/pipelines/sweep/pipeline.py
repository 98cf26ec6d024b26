"""The sweep pipeline: per avatar namespace, with the same world-space Gaussians and features as segment."""

from __future__ import annotations

from kedro.pipeline import Pipeline, node, pipeline

from faceparts_pipeline.pipelines.sweep import nodes
from faceparts_pipeline.segment.inputs import build_features, globalize_avatar


def create_pipeline(avatar_ids: list[str], scored: set[str] | None = None) -> Pipeline:
    """Cells of every avatar, a summary table and plots; MLflow child runs come from a hook."""
    scored = scored or set()
    pipes = []
    for avatar in avatar_ids:
        inputs = ["features", "global_gaussians", "point_cloud", "rig", "params:segment", "params:sweep", "params:regions"] + (
            ["ground_truth"] if avatar in scored else []
        )
        template = Pipeline(
            [
                node(globalize_avatar, ["point_cloud", "rig", "params:segment"], "global_gaussians", name="globalize"),
                node(build_features, "global_gaussians", "features", name="build_features"),
                node(nodes.sweep_cells, inputs, ["sweep_cells", "sweep_labels"], name="sweep_cells"),
                node(nodes.draw_sweep, ["point_cloud", "rig", "sweep_labels", "params:render"], "sweep_sheet", name="draw_sweep"),
            ]
        )
        shared = {"params:segment", "params:sweep", "params:render", "params:regions"}
        pipes.append(pipeline(template, namespace=avatar, parameters=shared))
    summary = Pipeline(
        [
            node(
                nodes.summarize_sweep,
                [f"{a}.sweep_cells" for a in avatar_ids],
                ["sweep_summary", "sweep_summary_csv"],
                name="summarize_sweep",
            ),
            node(nodes.plot_sweep, "sweep_summary", ["sweep_plot_k", "sweep_plot_eps", "sweep_plot_variants"], name="plot_sweep"),
            node(nodes.sweep_table, "sweep_summary", "sweep_table", name="sweep_table"),
        ]
    )
    return sum(pipes, Pipeline([])) + summary
