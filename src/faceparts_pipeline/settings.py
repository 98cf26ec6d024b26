"""Project settings (https://docs.kedro.org/en/stable/kedro_project_setup/settings.html)."""

from kedro.config import OmegaConfigLoader

CONFIG_LOADER_CLASS = OmegaConfigLoader
CONFIG_LOADER_ARGS = {
    "base_env": "base",
    "default_run_env": "local",
}

from faceparts_pipeline.hooks import AvatarEnvHook, FlatMlflowParamsHook, SweepRunsHook  # noqa: E402

HOOKS = (FlatMlflowParamsHook(), SweepRunsHook(), AvatarEnvHook())
