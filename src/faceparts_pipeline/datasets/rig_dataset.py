"""``RigDataset``: an avatar's rig — ``rig.npz``, or FLAME from ``flame_param.npz`` — as a :class:`Rig`.

Loading looks next to ``filepath`` in this order: ``rig.npz`` itself; GaussianAvatars'
``flame_param.npz`` posed with the user's FLAME model file (``flame_model``, from
``conf/local/globals.yml``; with ``FLAME_masks.pkl`` for named regions and GaussianAvatars' teeth
when the avatar needs them); a LAM avatar in the folder (a ``*.zip`` holding ``skin.glb`` +
``offset.ply``, or the two unpacked), its head mesh posed by ``arkit_clip.json`` beside it, else by
``lam_clip``, else by the project's own clip, over ``lam_timesteps`` (the same LAM avatar that
:class:`AvatarPLYDataset` reads, with the same binding); and for a plain 3DGS ``point_cloud.ply``
(no ``binding_0``), ``None``. So: rig.npz > flame_param.npz > LAM > plain 3DGS, the order of
:data:`faceparts_pipeline.formats.avatar_folder.RIG_ORDER`.
"""

from __future__ import annotations

import logging
from pathlib import Path, PurePosixPath
from typing import Any

from kedro.io.core import get_filepath_str

from faceparts_pipeline.datasets._file_dataset import BinaryFileDataset
from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.flame.rig import flame_rig, gaussian_avatars_model, tracked_vertex_counts
from faceparts_pipeline.formats.avatar_folder import (
    FLAME_PARAMS,
    LAM,
    OWN,
    PLAIN,
    POINT_CLOUD_FILE,
    RIG_ORDER,
    find_lam,
    first_present,
)
from faceparts_pipeline.formats.flame_model import load_flame_masks, load_flame_model
from faceparts_pipeline.formats.flame_params import read_flame_params
from faceparts_pipeline.formats.gaussian_ply import read_binding_max
from faceparts_pipeline.formats.rig_npz import read_rig_npz, write_rig_npz
from faceparts_pipeline.lam import read_lam_folder
from faceparts_pipeline.rig import Rig

log = logging.getLogger(__name__)


class RigDataset(BinaryFileDataset[Rig | None]):
    """Loads and saves a :class:`Rig` (faces, vertices per timestep, named regions).

    Example catalog entry::

        "{avatar}.rig":
          type: faceparts_pipeline.datasets.RigDataset
          filepath: data/01_raw/avatars/{avatar}/rig.npz
          flame_model: ${globals:flame.model,null}   # FLAME 2020 generic_model.pkl or flame2023.pkl
          flame_masks: ${globals:flame.masks,null}   # FLAME_masks.pkl (optional)
          lam_clip: ${globals:lam.clip,null}          # ARKit clip JSON for LAM avatars (optional)
          lam_timesteps: ${globals:lam.timesteps,20}  # rig timesteps of LAM avatars
    """

    def __init__(
        self,
        *,
        flame_model: str | None = None,
        flame_masks: str | None = None,
        lam_clip: str | None = None,
        lam_timesteps: int = 20,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self._flame_model, self._flame_masks = flame_model, flame_masks
        self._lam_clip, self._lam_timesteps = lam_clip, lam_timesteps

    def _decode(self, data: bytes, source: str) -> Rig:
        return read_rig_npz(data, source)

    def _encode(self, data: Rig) -> bytes:
        return write_rig_npz(data)

    def load(self) -> Rig | None:
        if self._version is not None:
            return super().load()
        folder = self._filepath.parent
        source = first_present(RIG_ORDER, self._present)
        if source == OWN:
            return super().load()
        if source == FLAME_PARAMS:
            return self._load_flame(get_filepath_str(folder / FLAME_PARAMS, self._protocol), folder)
        if source == LAM:
            return read_lam_folder(Path(get_filepath_str(folder, "file")), self._lam_clip, self._lam_timesteps)[1]
        if source == PLAIN:
            log.info("%s: plain 3DGS (no binding_0), so no rig", get_filepath_str(folder / POINT_CLOUD_FILE, self._protocol))
            return None
        raise AvatarInputError(
            get_filepath_str(self._filepath, self._protocol),
            None,
            f"a rig: rig.npz, or GaussianAvatars' {FLAME_PARAMS} or a LAM avatar (skin.glb + offset.ply, zipped or not) "
            "beside it (plain 3DGS, without binding_0, needs none)",
        )

    def _present(self, source: str) -> bool:
        """Whether the folder holds ``source`` (an :mod:`~faceparts_pipeline.formats.avatar_folder` name)."""
        folder = self._filepath.parent
        if source == OWN:
            return self._fs.exists(get_filepath_str(self._filepath, self._protocol))
        if source == FLAME_PARAMS:
            return self._fs.exists(get_filepath_str(folder / FLAME_PARAMS, self._protocol))
        if source == LAM:
            return self._protocol == "file" and find_lam(get_filepath_str(folder, "file")) is not None
        ply = get_filepath_str(folder / POINT_CLOUD_FILE, self._protocol)
        return self._fs.exists(ply) and read_binding_max(self._read(ply), ply) is None

    def _read(self, path: str) -> bytes:
        with self._fs.open(path, mode="rb") as handle:
            return handle.read()

    def _load_flame(self, params_path: str, folder: PurePosixPath) -> Rig:
        if not self._flame_model:
            raise AvatarInputError(
                params_path,
                None,
                "a FLAME model file to pose it with: put FLAME 2020 generic_model.pkl (or flame2023.pkl) somewhere "
                "outside the repository and set `flame: {model: /path/to/it}` in conf/local/globals.yml",
            )
        model = load_flame_model(self._read(self._flame_model), self._flame_model)
        params = read_flame_params(self._read(params_path), params_path, tracked_vertex_counts(model), model.num_shape)
        ply = get_filepath_str(folder / POINT_CLOUD_FILE, self._protocol)
        binding = read_binding_max(self._read(ply), ply) if self._fs.exists(ply) else None
        model = gaussian_avatars_model(model, params, binding, params_path, ply)
        masks = None
        if self._flame_masks:
            masks = load_flame_masks(self._read(self._flame_masks), self._flame_masks, model.num_vertices)
        rig = flame_rig(model, params, masks, params_path)
        teeth = " (with teeth)" * model.teeth
        log.info("%s: FLAME rig, %d timesteps, %d faces%s", params_path, rig.num_timesteps, rig.num_faces, teeth)
        return rig

    def _exists(self) -> bool:
        if super()._exists() or self._present(FLAME_PARAMS):
            return True
        return self._version is None and self._present(LAM)

    def _describe(self) -> dict[str, Any]:
        return {
            **super()._describe(),
            "flame_model": self._flame_model,
            "flame_masks": self._flame_masks,
            "lam_clip": self._lam_clip,
            "lam_timesteps": self._lam_timesteps,
        }
