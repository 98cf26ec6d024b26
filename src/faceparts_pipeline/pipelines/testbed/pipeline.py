"""The ``testbed`` pipeline: per head its landmarks, per (head, catalogue entry) a variant avatar, then the sheet."""

from __future__ import annotations

from functools import partial, update_wrapper

from kedro.pipeline import Pipeline, node

from faceparts_pipeline.pipelines.testbed import nodes
from faceparts_pipeline.testbed import parse_variant, variant_name


def variant_ids(heads: list[str], specs: list[str]) -> list[str]:
    """The avatar ids the pipeline writes, head by head in catalogue order."""
    out = []
    for head in heads:
        for spec in specs:
            styles, colour = parse_variant(spec)
            out.append(variant_name(head, styles, colour))
    return out


def create_pipeline(heads: list[str], specs: list[str]) -> Pipeline:
    """Grows every catalogue entry (``style``, ``style/colour``, ``style+style/colour``) on every head;
    writes each as an avatar folder."""
    nodes_: list = []
    cards: list[str] = []
    for head in heads:
        nodes_.append(
            node(
                nodes.face_landmarks,
                [f"{head}.point_cloud", f"{head}.rig"],
                f"{head}.face_landmarks",
                name=f"{head}.testbed_landmarks",
            )
        )
        card = update_wrapper(partial(nodes.head_card, head=head), nodes.head_card)
        inputs = [f"{head}.point_cloud", f"{head}.rig", f"{head}.ground_truth", "params:testbed"]
        nodes_.append(node(card, inputs, f"{head}.testbed_card", name=f"{head}.testbed_head_card"))
        cards.append(f"{head}.testbed_card")
        for spec in specs:
            styles, colour = parse_variant(spec)
            name = variant_name(head, styles, colour)
            grow = update_wrapper(partial(nodes.grow_variant, head=head, spec=spec), nodes.grow_variant)
            nodes_.append(
                node(
                    grow,
                    [f"{head}.point_cloud", f"{head}.rig", f"{head}.ground_truth", f"{head}.face_landmarks", "params:testbed"],
                    [f"{name}.point_cloud", f"{name}.rig", f"{name}.ground_truth", f"{name}.testbed_card"],
                    name=f"{name}.testbed_grow",
                )
            )
            cards.append(f"{name}.testbed_card")
    if heads:
        nodes_.append(
            node(
                nodes.draw_catalogue, ["params:testbed", *cards], ["testbed_sheet", "testbed_catalogue"], name="testbed_catalogue"
            )
        )
    return Pipeline(nodes_)
