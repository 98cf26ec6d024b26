"""Code and YAML say the same: every conf/base/parameters_*.yml parses, and every value it shows is its dataclass's default.

A default lives in one place, the dataclass field. The YAML shows the settings a user would change (fields declared
with ``setting``): each must be there, with the default's value. Fields it leaves out are declared ``code_only``;
``run_list`` fields (the project's avatars, transfers and variants) are the one kind whose YAML value differs.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pytest
import yaml

from faceparts_pipeline.demo.avatars import DemoSettings, demo_settings
from faceparts_pipeline.evaluate.protocol import EvaluateSettings, resolve_settings
from faceparts_pipeline.parameters import CODE_ONLY, is_code_only, is_run_list, parse_fields
from faceparts_pipeline.project_config import DemoIds, demo_ids_settings
from faceparts_pipeline.regions.settings import RegionSettings, region_settings
from faceparts_pipeline.render.framing import RenderSettings, render_settings
from faceparts_pipeline.segment.settings import SegmentSettings, segment_settings
from faceparts_pipeline.segment.sweep_grid import SweepSettings, sweep_settings
from faceparts_pipeline.swap.plan import SwapSettings, swap_settings
from faceparts_pipeline.testbed.settings import TestbedSettings
from faceparts_pipeline.testbed.settings import testbed_settings as parse_testbed

CONF = Path(__file__).resolve().parents[1] / "conf" / "base"
# block -> (its settings classes, the function the nodes parse it with)
BLOCKS: dict[str, tuple[tuple[type, ...], Callable[[Any], Any]]] = {
    "segment": ((SegmentSettings,), segment_settings),
    "regions": ((RegionSettings,), region_settings),
    "render": ((RenderSettings,), render_settings),
    "evaluate": ((EvaluateSettings,), resolve_settings),
    "swap": ((SwapSettings,), swap_settings),
    "sweep": ((SweepSettings,), sweep_settings),
    "synthesize": ((DemoIds, DemoSettings), lambda block: (demo_ids_settings(block), demo_settings(block))),
    "testbed": ((TestbedSettings,), parse_testbed),
}


def _default(field: dataclasses.Field) -> Any:
    return field.default_factory() if field.default is dataclasses.MISSING else field.default


def _disagreements(cls: type, block: Mapping[str, Any], file: str, key: str) -> list[str]:
    """Where ``block`` (a YAML mapping) and ``cls``'s defaults disagree, recursing into nested settings."""
    problems = []
    hints = typing.get_type_hints(cls)
    for field in dataclasses.fields(cls):
        where = f"{file}: {key}.{field.name}"
        if CODE_ONLY not in field.metadata:
            problems.append(f"{where}: declared without setting() / code_only() / run_list()")
        elif field.name not in block:
            if not is_code_only(field):
                problems.append(f"{where}: a setting the YAML does not show (show it, or declare it code_only)")
        elif is_code_only(field):
            problems.append(f"{where}: the YAML shows it, yet it is declared code_only")
        elif is_run_list(field):
            continue
        elif dataclasses.is_dataclass(hints[field.name]) and isinstance(block[field.name], Mapping):
            problems += _disagreements(hints[field.name], block[field.name], file, f"{key}.{field.name}")
        else:
            value = parse_fields(cls, {field.name: block[field.name]}, file, key)[field.name]
            if value != _default(field):
                problems.append(f"{where}: the YAML says {value!r}, the code's default is {_default(field)!r}")
    return problems


def test_every_parameters_file_has_a_settings_class():
    blocks = {key for path in CONF.glob("parameters_*.yml") for key in yaml.safe_load(path.read_text())}
    assert blocks == set(BLOCKS)


@pytest.mark.parametrize("name", sorted(BLOCKS))
def test_the_yaml_shows_the_code_defaults(name):
    file = f"parameters_{name}.yml"
    block = yaml.safe_load((CONF / file).read_text())[name]
    classes, parse = BLOCKS[name]
    parse(block)  # the nodes' own parsing takes it
    problems = []
    for cls in classes:
        names = {f.name for f in dataclasses.fields(cls)}
        problems += _disagreements(cls, {k: v for k, v in block.items() if k in names}, file, name)
    known = {f.name for cls in classes for f in dataclasses.fields(cls)}
    problems += [f"{file}: {name}.{k}: no such setting" for k in block if k not in known]
    assert not problems, "\n".join(problems)


def test_a_disagreement_is_found():
    """The check itself: a YAML value unlike the default, a setting left out, one declared code-only yet shown."""
    problems = _disagreements(RenderSettings, {"image_size": 100, "rules": 1, "sheet_timesteps": 4}, "f.yml", "render")
    assert "f.yml: render.image_size: the YAML says 100, the code's default is 288" in problems
    assert any(p.startswith("f.yml: render.views: a setting the YAML does not show") for p in problems)
    code = _disagreements(SegmentSettings, {"split": {"min_size": 3}}, "f.yml", "segment")
    assert "f.yml: segment.split.min_size: the YAML shows it, yet it is declared code_only" in code


@pytest.mark.parametrize("env", sorted(p.name for p in CONF.parent.iterdir() if p.is_dir() and p.name not in ("base", "local")))
def test_every_environment_parses(env):
    """The configuration environments (conf/realheads, conf/testbed) replace whole blocks: each still parses."""
    for path in sorted((CONF.parent / env).glob("parameters*.yml")):
        for name, block in (yaml.safe_load(path.read_text()) or {}).items():
            if name in BLOCKS:
                BLOCKS[name][1](block)
