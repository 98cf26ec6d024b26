"""Project settings (https://docs.kedro.org/en/stable/kedro_project_setup/settings.html)."""

from kedro.config import OmegaConfigLoader
from omegaconf.resolvers import oc

CONFIG_LOADER_CLASS = OmegaConfigLoader
CONFIG_LOADER_ARGS = {
    "base_env": "base",
    "default_run_env": "local",
    "custom_resolvers": {"oc.env": oc.env},  # globals.yml: data_root from FACEPARTS_DATA_ROOT
    # an env's parameters merge into base's key by key: with Kedro's default (destructive) merge, a
    # `--params segment.training.x=..` under KEDRO_ENV=realheads replaced base's whole `segment` block
    "merge_strategy": {"parameters": "soft"},
}

from faceparts_pipeline.hooks import AvatarEnvHook, FlatMlflowParamsHook, SweepRunsHook  # noqa: E402

HOOKS = (FlatMlflowParamsHook(), SweepRunsHook(), AvatarEnvHook())
