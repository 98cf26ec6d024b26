"""Project settings (https://docs.kedro.org/en/stable/kedro_project_setup/settings.html)."""

from omegaconf.resolvers import oc

from faceparts_pipeline.config_loader import ProjectConfigLoader

CONFIG_LOADER_CLASS = ProjectConfigLoader  # Kedro's, with --params that keep the rest of their block
CONFIG_LOADER_ARGS = {
    "base_env": "base",
    "default_run_env": "local",
    "custom_resolvers": {"oc.env": oc.env},  # globals.yml: data_root from FACEPARTS_DATA_ROOT
}

from faceparts_pipeline.hooks import (  # noqa: E402
    AvatarEnvHook,
    BatchedMlflowHook,
    DenormalsHook,
    FlatMlflowParamsHook,
    SweepRunsHook,
)

# kedro-mlflow's hook comes last, so that it runs first (pluggy calls the last registered first), as the plugin's own
# did: it opens the run the others log into. Its batched form replaces the plugin's (hooks.BatchedMlflowHook says why).
HOOKS = (DenormalsHook(), FlatMlflowParamsHook(), SweepRunsHook(), AvatarEnvHook(), BatchedMlflowHook())
DISABLE_HOOKS_FOR_PLUGINS = ("kedro_mlflow", "kedro-mlflow")  # its metadata name, and the name it is installed by
