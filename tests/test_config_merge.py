"""Run-time parameters override one key of a block in every conf env, not the whole block."""

from pathlib import Path

from faceparts_pipeline.settings import CONFIG_LOADER_ARGS, CONFIG_LOADER_CLASS

CONF = Path(__file__).resolve().parents[1] / "conf"


def _parameters(env: str, runtime_params: dict | None = None) -> dict:
    loader = CONFIG_LOADER_CLASS(str(CONF), env=env, runtime_params=runtime_params, **CONFIG_LOADER_ARGS)
    return loader["parameters"]


def test_a_params_override_under_realheads_keeps_the_rest_of_the_block():
    base = _parameters("realheads")
    changed = _parameters("realheads", {"segment": {"training": {"cpu_bf16": True}}})
    assert changed["segment"]["training"]["cpu_bf16"] is True
    assert changed["segment"]["model"] == base["segment"]["model"]  # was dropped by Kedro's destructive merge
    rest = {k: v for k, v in changed["segment"]["training"].items() if k != "cpu_bf16"}
    assert rest == {k: v for k, v in base["segment"]["training"].items() if k != "cpu_bf16"}


def test_a_block_the_env_sets_still_replaces_bases_and_takes_the_override():
    base_sweep = _parameters("base")["sweep"]
    changed = _parameters("realheads", {"sweep": {"min_samples": 25}})
    assert changed["sweep"]["min_samples"] == 25
    assert changed["sweep"]["avatars"] == _parameters("realheads")["sweep"]["avatars"] != base_sweep["avatars"]
    assert set(changed["sweep"]) == set(_parameters("realheads")["sweep"])  # realheads' block, not base's merged in


def test_the_realheads_env_still_sets_its_own_blocks():
    params = _parameters("realheads")
    assert params["avatars"] == ["lam_nyx", "lam_p2-1"]
    assert [t["source"] for t in params["swap"]["transfers"]] == ["lam_p2-1", "lam_nyx"]
    assert params["sweep"]["avatars"][:2] == ["lam_nyx", "lam_p2-1"]
    assert params["segment"] == _parameters("base")["segment"]  # realheads leaves segment to base
