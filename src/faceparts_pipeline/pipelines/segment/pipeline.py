"""One namespaced segment pipeline per avatar."""

from __future__ import annotations

from kedro.pipeline import Pipeline, node, pipeline

from faceparts_pipeline.pipelines.segment import nodes, region_nodes
from faceparts_pipeline.segment.inputs import build_features, globalize_avatar


def _template(with_scores: bool) -> Pipeline:
    steps = [
        node(
            region_nodes.find_avatar_regions,
            ["point_cloud", "rig", "params:regions"],
            ["regions", "gaussian_regions", "regions_sheet"],
            name="find_regions",
        ),
        node(region_nodes.region_scores, ["regions", "rig"], "region_scores", name="score_regions"),
        node(globalize_avatar, ["point_cloud", "rig", "params:segment"], "global_gaussians", name="globalize"),
        node(build_features, "global_gaussians", "features", name="build_features"),
        node(nodes.train_model, ["features", "params:segment"], ["disentangler", "training_history"], name="train_disentangler"),
        node(nodes.label_gaussians, ["disentangler", "features"], "channels", name="label"),
        node(
            nodes.cluster_segments,
            ["global_gaussians", "channels", "rig", "point_cloud", "gaussian_regions", "params:segment"],
            "clusters",
            name="dbscan",
        ),
        node(
            nodes.catalog_segments,
            ["point_cloud", "global_gaussians", "clusters", "gaussian_regions", "params:segment"],
            ["segments", "segment_gaussians", "segment_plys"],
            name="catalog_segments",
        ),
        node(
            nodes.draw_segments,
            ["point_cloud", "rig", "clusters", "segments", "params:render"],
            "segment_sheet",
            name="draw_segments",
        ),
    ]
    metric_inputs = ["training_history", "clusters", "segments", "region_scores"]
    if with_scores:
        scored = node(nodes.score_segmentation, ["clusters", "segments", "ground_truth"], "segmentation_scores", name="score")
        steps.append(scored)
        metric_inputs.append("segmentation_scores")
    steps.append(node(nodes.segment_metrics, metric_inputs, "segment_metrics", name="metrics"))
    return Pipeline(steps)


def create_pipeline(avatar_ids: list[str], scored: set[str] | None = None) -> Pipeline:
    """Segment every avatar in its own namespace; ``scored`` avatars have a ground-truth table."""
    scored = scored or set()
    pipes = [
        pipeline(_template(avatar in scored), namespace=avatar, parameters={"params:segment", "params:render", "params:regions"})
        for avatar in avatar_ids
    ]
    return sum(pipes, Pipeline([]))
