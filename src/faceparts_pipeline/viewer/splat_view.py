"""The avatar on the page: one viser splat node per group, posed per timestep, sent once per change.

Switching the timestep or the avatar sends each group's splats once (computed arrays are cached per
avatar and timestep); showing, hiding or isolating a group only flips node visibility, and tinting
resends that group's colours.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import viser

from faceparts_pipeline.rig import Rig
from faceparts_pipeline.viewer.scene import DisplayFrame, Group, SplatArrays, splat_arrays

MODES = ("shown", "hidden", "tinted")
NO_ISOLATE = "(none)"
CACHE_SIZE = 64  # (avatar, timestep) entries: 64 x 100k Gaussians ~ 400 MB at most


@dataclass
class Shown:
    """What is on the page: an avatar (or a transfer preview), its groups and their display modes."""

    key: str  # avatar id, or ``preview:<transfer>``
    table: pd.DataFrame
    rig: Rig | None
    frame: DisplayFrame
    groups: list[Group]
    modes: dict[str, str] = field(default_factory=dict)
    isolated: str = NO_ISOLATE
    overlay: np.ndarray | None = None  # per-Gaussian RGB shown instead of the avatar's own colours

    @property
    def num_timesteps(self) -> int:
        return self.rig.num_timesteps if self.rig is not None else 1

    def visible(self, key: str) -> bool:
        if self.isolated != NO_ISOLATE:
            return key == self.isolated
        return self.modes.get(key, "shown") != "hidden"


class SplatView:
    """Draws a :class:`Shown` into a viser scene, one node per group under ``/avatar``."""

    def __init__(self, server: viser.ViserServer) -> None:
        self.server = server
        self.shown: Shown | None = None
        self.timestep = 0
        self._nodes: dict[str, viser.GaussianSplatHandle] = {}
        self._sent: dict[str, tuple] = {}  # group -> (timestep, colour state) last sent
        self._cache: OrderedDict[tuple[str, int], SplatArrays] = OrderedDict()
        self._lock = threading.RLock()
        self.on_drawn: list[Callable[[], None]] = []

    def arrays(self, shown: Shown, timestep: int) -> SplatArrays:
        """The avatar's splat arrays at a timestep, computed once per (avatar, timestep)."""
        key = (shown.key, timestep)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
        arrays = splat_arrays(shown.table, shown.rig, timestep, shown.frame)
        with self._lock:
            self._cache[key] = arrays
            while len(self._cache) > CACHE_SIZE:
                self._cache.popitem(last=False)
        return arrays

    def forget(self, prefix: str) -> None:
        """Drop cached arrays of avatars whose key starts with ``prefix`` (a preview that changed)."""
        with self._lock:
            for key in [k for k in self._cache if k[0].startswith(prefix)]:
                del self._cache[key]

    def show(self, shown: Shown, timestep: int | None = None) -> None:
        """Replace what is on the page (all nodes are rebuilt)."""
        with self._lock:
            for handle in self._nodes.values():
                handle.remove()
            self._nodes.clear()
            self._sent.clear()
            self.shown = shown
            self.timestep = min(self.timestep if timestep is None else timestep, shown.num_timesteps - 1)
            self.draw()

    def set_timestep(self, timestep: int) -> None:
        with self._lock:
            self.timestep = int(timestep)
            self.draw()

    def draw(self) -> None:
        """Send what changed since the last draw: splats of groups whose timestep or colours changed, visibility."""
        with self._lock:
            shown = self.shown
            if shown is None:
                return
            arrays = self.arrays(shown, self.timestep)
            with self.server.atomic():
                for group in shown.groups:
                    tinted = shown.modes.get(group.key) == "tinted"
                    state = (self.timestep, tinted, shown.overlay is not None)
                    visible = shown.visible(group.key)
                    handle = self._nodes.get(group.key)
                    if self._sent.get(group.key) != state and (visible or handle is None):
                        colours = group.colour if tinted else (None if shown.overlay is None else shown.overlay[group.index])
                        part = arrays.subset(group.index, colours)
                        if handle is None:
                            handle = self.server.scene.add_gaussian_splats(
                                f"/avatar/{group.key}",
                                centers=part.centers,
                                covariances=part.covariances,
                                rgbs=part.rgbs,
                                opacities=part.opacities,
                                visible=visible,
                            )
                            self._nodes[group.key] = handle
                        else:
                            handle.set_gaussians(part.centers, part.covariances, part.rgbs, part.opacities)
                        self._sent[group.key] = state
                    handle.visible = visible
            for callback in self.on_drawn:
                callback()
