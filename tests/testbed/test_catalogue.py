"""The catalogue's names and the testbed environment's avatar list."""

from __future__ import annotations

import pytest
import yaml

from faceparts_pipeline.pipelines.testbed.pipeline import variant_ids
from faceparts_pipeline.testbed import COLOURS, STYLES, parse_variant, variant_name
from tests.pipelines.conftest import PROJECT_ROOT


def test_every_style_writes_known_parts_and_the_issue_lists_them_all():
    kinds = {"beard", "mustache", "left_eyebrow", "right_eyebrow", "skin"}
    for style in STYLES.values():
        assert set(style.parts) <= kinds, style.name
        assert len(style.regions) == len(style.parts) or style.kind in ("bald", "clean_shaven"), style.name
    wanted = {"full_beard", "goatee_short", "goatee_long", "chin_strap", "soul_patch", "stubble", "pencil_mustache"}
    wanted |= {"chevron_mustache", "horseshoe_mustache", "handlebar_mustache", "thin_brows", "thick_brows", "bushy_brows"}
    assert wanted | {"joined_brows", "bald", "clean_shaven"} <= set(STYLES)
    assert set(COLOURS) == {"black", "brown", "blond", "grey", "red"}


def test_bad_catalogue_entries_name_what_was_expected():
    with pytest.raises(ValueError, match="unknown style .goatee. in .goatee."):
        parse_variant("goatee")
    with pytest.raises(ValueError, match="unknown colour 'green'"):
        parse_variant("full_beard/green")
    with pytest.raises(ValueError, match="takes no colour"):
        parse_variant("bald/red")
    assert variant_name("lam_nyx", "full_beard", "red") == "lam_nyx__full_beard_red"


def test_the_testbed_environment_segments_every_variant_it_grows():
    conf = yaml.safe_load((PROJECT_ROOT / "conf" / "testbed" / "parameters.yml").read_text())
    base = yaml.safe_load((PROJECT_ROOT / "conf" / "base" / "parameters_testbed.yml").read_text())["testbed"]
    heads = conf["testbed"]["heads"]  # the heads as they are (a swap's target), then the variants
    assert conf["avatars"] == [*heads, *variant_ids(heads, conf["testbed"]["variants"])]
    assert conf["testbed"]["variants"] == base["variants"]  # the environment grows the base catalogue
