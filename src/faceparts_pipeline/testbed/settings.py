"""The ``testbed`` parameters (``parameters_testbed.yml``) as one frozen dataclass."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from faceparts_pipeline.parameters import from_mapping, run_list, setting
from faceparts_pipeline.testbed.sheet import SheetSettings


@dataclass(frozen=True)
class TestbedSettings:
    """The heads, the catalogue entries grown on each, the seed and the contact sheet. ``heads`` and ``variants`` are
    read when the pipelines are built."""

    __test__ = False  # not a pytest test class, whatever its name

    heads: tuple[str, ...] | None = setting(None)  # avatar ids with a ground_truth.parquet; None: the demo avatars
    seed: int = setting(25)
    variants: tuple[str, ...] = run_list(())  # `style`, `style/colour` or `style+style/colour`
    sheet: SheetSettings = setting(SheetSettings())


def testbed_settings(params: Mapping[str, Any] | TestbedSettings | None) -> TestbedSettings:
    """The ``testbed`` block as :class:`TestbedSettings` (settings already parsed pass through)."""
    if isinstance(params, TestbedSettings):
        return params
    return from_mapping(TestbedSettings, params, "parameters_testbed.yml", "testbed")
