"""Project settings (https://docs.kedro.org/en/stable/kedro_project_setup/settings.html)."""

from omegaconf.resolvers import oc

from faceparts_pipeline.config_loader import ProjectConfigLoader

CONFIG_LOADER_CLASS = ProjectConfigLoader  # Kedro's, with --params that keep the rest of their block
CONFIG_LOADER_ARGS = {
    "base_env": "base",
    "default_run_env": "local",
    "custom_resolvers": {"oc.env": oc.env},  # globals.yml: data_root from FACEPARTS_DATA_ROOT
}

from faceparts_pipeline.hooks import AvatarEnvHook, DenormalsHook, FlatMlflowParamsHook, SweepRunsHook  # noqa: E402

HOOKS = (DenormalsHook(), FlatMlflowParamsHook(), SweepRunsHook(), AvatarEnvHook())
