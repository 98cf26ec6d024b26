"""The project's command line: ``faceparts-pipeline swap``, and ``run``'s error for a list cut at its commas."""

from __future__ import annotations

import click
import pandas as pd
import pytest
from kedro.framework.cli.project import run as kedro_run

from faceparts_pipeline.__main__ import main
from faceparts_pipeline.cli import cli, comma_split_hint, run, split_segments, swap
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.swap.plan import pick_segments, plan_transfers

COMMA_FORM = "swap.source=demo_04,swap.segments=[mustache,left_eyebrow],swap.target=demo_05"
WORKING = (
    'kedro run --pipelines=swap --params "swap.source=demo_04,swap.segments=mustache+left_eyebrow,swap.target=demo_05"',
    "faceparts-pipeline swap --source demo_04 --segments mustache left_eyebrow --target demo_05",
)


@pytest.mark.parametrize(
    "args",
    [["--pipelines=swap", "--params", COMMA_FORM], ["run", "--pipelines=swap", "--params", COMMA_FORM]],
    ids=["faceparts-pipeline", "faceparts-pipeline run"],
)
def test_the_comma_form_fails_before_running_and_prints_the_working_commands(args):
    with pytest.raises(click.BadParameter) as info:
        main(args, standalone_mode=False)
    message = info.value.format_message()
    assert "splits at every comma" in message and all(command in message for command in WORKING), message


def test_kedro_run_is_the_projects_run_with_the_same_options_as_kedros():
    assert cli.commands["run"] is run and [p.name for p in run.params] == [p.name for p in kedro_run.params]
    ctx = run.make_context("run", ["--pipelines=swap", "--params", "swap.source=a,swap.segments=[beard],swap.n=4"])
    assert ctx.params["params"] == {"swap": {"source": "a", "segments": ["beard"], "n": 4}}  # what parses stays Kedro's


def test_hints_only_where_kedro_would_fail():
    assert comma_split_hint("swap.source=a,swap.segments=[beard],swap.target=b") is None
    assert comma_split_hint("swap.segments=mustache+left_eyebrow") is None
    other = comma_split_hint("evaluate.timesteps=2,evaluate.classes=[a,b]")
    assert "`evaluate.classes=[a,b]`" in other and "conf/local" in other
    options = comma_split_hint("swap.source=x,swap.segments=[a,b,c],swap.target=y,swap.n=5,swap.hair_transplant=true")
    assert "faceparts-pipeline swap --source x --segments a b c --target y --n 5 --hair-transplant" in options


def test_swap_takes_several_segments_after_one_option():
    ctx = swap.make_context("swap", ["--source", "a", "--segments", "mustache", "left_eyebrow", "--target", "b", "--n", "3"])
    assert ctx.params["segments"] == ("mustache", "left_eyebrow") and ctx.params["n"] == 3
    assert ctx.params["strategy"] is None and ctx.params["hair_transplant"] is None  # unset: the conf's values apply
    assert split_segments(("mustache+left_eyebrow", "hair,beard", "[eyes]")) == [
        "mustache",
        "left_eyebrow",
        "hair",
        "beard",
        "eyes",
    ]
    with pytest.raises(click.BadParameter, match="overlap"):
        swap.make_context("swap", ["--source", "a", "--segments", "x", "--target", "b", "--strategy", "blend"])
    with pytest.raises(click.MissingParameter, match="segments"):
        swap.make_context("swap", ["--source", "a", "--target", "b"])


def test_segments_joined_with_plus_are_several_segments():
    (transfer,) = plan_transfers({"source": "a", "segments": "mustache+left_eyebrow", "target": "b"})
    assert transfer["segments"] == ["mustache", "left_eyebrow"] and transfer["name"] == "a__mustache+left_eyebrow__b"


def test_an_unknown_segment_names_the_avatar_and_the_command_that_takes_several():
    segments = pd.DataFrame({"segment_id": ["c0_s0", "c1_s0"], "name": ["hair", "skin"]})
    assert pick_segments(segments, ["skin", "c0_s0"], "demo_01") == ["c1_s0", "c0_s0"]
    with pytest.raises(AvatarInputError) as info:
        pick_segments(segments, ["mustache"], "demo_01")
    message = str(info.value)
    assert message.startswith("demo_01.segments, field 'name'") and "'mustache'" in message and "['hair', 'skin']" in message
    assert "swap.segments=a+b" in message and "faceparts-pipeline swap --source demo_01 --segments a b" in message
