"""Kedro's OmegaConfigLoader with run-time parameters that override one key, in every conf env.

Kedro 1.x merges ``--params`` into base's parameters and, separately, into the run env's, then lets
the env replace base's top-level blocks (its default, destructive merge). Under an env with
parameter files of its own (``KEDRO_ENV=realheads``), ``--params segment.training.cpu_bf16=true``
therefore replaced base's whole ``segment`` block with ``{training: {cpu_bf16: true}}``. Here a
block the env's files do not set stays base's (with the run-time value merged in); a block the env
sets still replaces base's, as Kedro documents.
"""

from __future__ import annotations

from typing import Any

from kedro.config import OmegaConfigLoader


class ProjectConfigLoader(OmegaConfigLoader):
    """OmegaConfigLoader whose ``--params`` never drop a block the run env does not set."""

    def _merge_configs(self, config: dict[str, Any], env_config: dict[str, Any], key: str, env_path: str) -> Any:
        if key == "parameters" and self.runtime_params and env_config:
            _, env_files, *_ = self._read_raw_config(key)
            own = {name for file_config in env_files.values() for name in file_config}
            env_config = {name: value for name, value in env_config.items() if name in own or name not in config}
        return super()._merge_configs(config, env_config, key, env_path)
