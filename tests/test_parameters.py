"""The settings mechanism: a YAML block parsed into a frozen dataclass, with one error form."""

from __future__ import annotations

from dataclasses import FrozenInstanceError, dataclass
from typing import Literal

import pytest

from faceparts_pipeline.parameters import SettingsError, code_only, from_mapping, is_code_only, parse_fields, setting, validate


@dataclass(frozen=True)
class Inner:
    share: float = setting(0.3, ge=0, lt=1)
    rule: Literal["auto", "knee"] | float = setting("auto", gt=0)
    names: tuple[str, ...] = setting(("a",))


@dataclass(frozen=True)
class Outer:
    inner: Inner = setting(Inner())
    views: dict[str, tuple[float, float]] = code_only({"front": (0.0, 0.0)})
    count: int | None = setting(None, ge=1)


def test_a_block_is_parsed_with_defaults_and_converted():
    parsed = from_mapping(Outer, {"inner": {"rule": 0.01, "names": ["b", "c"]}, "views": {"side": [90, 0]}}, "f.yml", "outer")
    assert parsed == Outer(Inner(0.3, 0.01, ("b", "c")), {"side": (90.0, 0.0)}, None)
    assert from_mapping(Outer, None, "f.yml", "outer") == Outer()
    assert is_code_only(Outer.__dataclass_fields__["views"]) and not is_code_only(Outer.__dataclass_fields__["count"])
    with pytest.raises(FrozenInstanceError):
        parsed.count = 3  # type: ignore[misc]


@pytest.mark.parametrize(
    ("block", "message"),
    [
        ({"inner": {"share": 1}}, "parameters_x.yml: outer.inner.share: expected a number in [0, 1), got 1"),
        ({"inner": {"share": True}}, "parameters_x.yml: outer.inner.share: expected a number in [0, 1), got True"),
        ({"inner": {"rule": "elbow"}}, "parameters_x.yml: outer.inner.rule: expected one of 'auto', 'knee' or a number > 0"),
        ({"inner": {"names": "a"}}, "parameters_x.yml: outer.inner.names: expected a list of strings, got 'a'"),
        ({"views": {"side": [90]}}, "parameters_x.yml: outer.views.side: expected a list of 2 numbers, got [90]"),
        ({"count": 0}, "parameters_x.yml: outer.count: expected null or an integer >= 1, got 0"),
        ({"cont": 3}, "parameters_x.yml: outer: expected keys among inner, views, count, got ['cont']"),
        ({"inner": 3}, "parameters_x.yml: outer.inner: expected a mapping of share, rule, names, got 3"),
    ],
)
def test_every_error_names_the_file_the_key_and_what_was_expected(block, message):
    with pytest.raises(SettingsError) as error:
        from_mapping(Outer, block, "parameters_x.yml", "outer")
    assert str(error.value).startswith(message)


def test_overrides_are_checked_alone_and_settings_built_in_code_are_validated():
    assert parse_fields(Inner, {"share": 0}, "f.yml", "inner") == {"share": 0.0}
    assert validate(Inner(share=0.5), "f.yml", "inner") == Inner(share=0.5)
    with pytest.raises(SettingsError, match="f.yml: inner.share"):
        validate(Inner(share=2.0), "f.yml", "inner")
