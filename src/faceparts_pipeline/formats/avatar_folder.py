"""Which file of an avatar folder an avatar is read from: the one place that says which file wins.

An avatar folder (``data/01_raw/avatars/<id>/``) may hold several of the formats of docs/formats.md; the
catalog's two datasets for it ask :func:`first_present` with these orders:

- the Gaussians (``AvatarPLYDataset``): its own PLY (``point_cloud.ply``), else the antimatter15 ``.splat``
  of the same name beside it, else a LAM avatar in the folder (a ``*.zip`` holding ``skin.glb`` +
  ``offset.ply``, or the two unpacked);
- the rig (``RigDataset``): its own ``rig.npz``, else GaussianAvatars' ``flame_param.npz`` (posed with the
  user's FLAME model), else the LAM avatar, else none for a plain 3DGS ``point_cloud.ply`` (no
  ``binding_0``); with none of these the rig is missing (an error naming what was looked for).

A versioned dataset (a pipeline's output) reads only its own file.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

OWN = "own"  # the dataset's own file (its filepath)
SPLAT = "splat"  # the own PLY's name with .splat
FLAME_PARAMS = "flame_param.npz"
LAM = "lam"  # a LAM avatar in the folder
PLAIN = "plain"  # a point_cloud.ply without binding_0: a plain 3DGS capture, no rig

POINT_CLOUD_FILE = "point_cloud.ply"
GAUSSIANS_ORDER: tuple[str, ...] = (OWN, SPLAT, LAM)
RIG_ORDER: tuple[str, ...] = (OWN, FLAME_PARAMS, LAM, PLAIN)


def first_present(order: Sequence[str], present: Callable[[str], bool]) -> str | None:
    """The first source of ``order`` that ``present`` finds, asking each in turn until one is; None if none is."""
    return next((source for source in order if present(source)), None)
