"""Group clustering inside each bottleneck channel, and what becomes of the points no cluster takes.

Methods (``method``):

- ``dbscan``: the paper's DBSCAN (scikit-learn) on global xyz.
- ``surface``: connected components over the mesh surface (:mod:`faceparts_pipeline.segment.surface`):
  Gaussians of a channel are joined when the faces they are bound to are at most ``surface_rings``
  shared-vertex steps apart (``auto``: from the channel's spacing on the mesh). A departure from the
  paper; it needs a rig and a binding, and falls back to ``dbscan`` without them.
- ``hdbscan``: scikit-learn's HDBSCAN on global xyz (density-adaptive; no eps).

eps rules (``eps``; the DBSCAN radius, also the optional radius of ``surface``):

- ``auto``: ``SPACING_MULTIPLE`` x the channel's median distance to its ``min_samples``-th neighbour
  (the point itself counted, as DBSCAN counts it). It follows the channel's own spacing, so dense
  and sparse avatars get the same behaviour: a point whose neighbourhood is down to
  ``1 / SPACING_MULTIPLE**2`` of the median surface density is still a core point.
- ``knee``: the knee of the channel's k-distance curve (the former ``auto``); on real heads it lands
  on the sparse tail (1.5-2 cm) and merges neighbouring parts.
- a number: metres, as in the paper (0.001-0.02 for FLAME-scale heads).

Noise (``noise``): ``drop`` (the paper) leaves it out; ``keep`` makes each channel's noise one explicit
segment; ``attach`` gives every noise point the cluster of its nearest clustered neighbour of the
same channel in space. ``was_noise`` always tells which points were noise before that.

Mesh pieces (``whole_pieces``, a departure): every connected piece of the mesh but the largest (the
eyeballs, teeth) is made one segment whatever the channels of its Gaussians; the network gives an
eye's iris and sclera different channels, and an eyeball only moves as a whole. ``channel`` of the
result files such a segment under the piece's majority channel.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree
from sklearn.cluster import DBSCAN, HDBSCAN
from sklearn.neighbors import NearestNeighbors

from faceparts_pipeline.errors import AvatarInputError
from faceparts_pipeline.parameters import from_mapping, setting
from faceparts_pipeline.segment.surface import NOISE, auto_rings, face_adjacency, face_step, mesh_pieces, surface_components

log = logging.getLogger(__name__)
SPACING_MULTIPLE = 2.0  # eps "auto" = this x the median min_samples-neighbour distance of the channel
SURFACE_RINGS = "auto"  # surface: bound faces at most this many shared-vertex steps apart are neighbours
SURFACE_CORE = False  # surface: True = DBSCAN's core rule over the mesh; False = plain connected components
PARAMS_SOURCE = "parameters_segment.yml"


@dataclass(frozen=True)
class ClusterResult:
    """Cluster id per Gaussian (``-1`` noise, ids restart in each channel), eps per channel, and who was noise."""

    cluster: np.ndarray  # (N,) int32
    eps: dict[int, float]
    was_noise: np.ndarray = field(default_factory=lambda: np.empty(0, dtype=bool))  # (N,) before attach/keep
    method: str = "dbscan"  # the method that ran (``surface`` falls back to ``dbscan`` without a binding)
    rings: dict[int, int] = field(default_factory=dict)  # surface: the ring reach used per channel
    channel: np.ndarray | None = None  # (N,) the channel each Gaussian's segment is filed under (see ``whole_pieces``)


def _kth_distances(points: np.ndarray, min_samples: int, max_points: int, seed: int) -> np.ndarray:
    if len(points) <= min_samples:
        raise ValueError(f"k-distance needs more than min_samples={min_samples} points, found {len(points)}")
    sample = points
    if len(points) > max_points:  # the curve's shape is stable under subsampling; keeps it fast
        sample = points[np.random.default_rng(seed).choice(len(points), max_points, replace=False)]
    nn = NearestNeighbors(n_neighbors=min_samples).fit(points)
    return np.sort(nn.kneighbors(sample)[0][:, -1])


def knee_eps(points: np.ndarray, min_samples: int, max_points: int = 20000, seed: int = 0) -> float:
    """eps at the knee of the k-distance curve (k = ``min_samples``): the farthest point below its chord."""
    distances = _kth_distances(points, min_samples, max_points, seed)
    x = np.linspace(0.0, 1.0, len(distances))
    span = distances[-1] - distances[0]
    if span <= 0:
        return float(distances[-1]) or 1e-6
    y = (distances - distances[0]) / span
    knee = int(np.argmax(x - y))  # farthest below the chord of the convex, rising curve
    return float(distances[knee])


def spacing_eps(
    points: np.ndarray, min_samples: int, multiple: float = SPACING_MULTIPLE, max_points: int = 20000, seed: int = 0
) -> float:
    """``multiple`` x the median distance to the ``min_samples``-th neighbour: eps from the points' own spacing."""
    distances = _kth_distances(points, min_samples, max_points, seed)
    return float(multiple * np.median(distances)) or 1e-6


@dataclass(frozen=True)
class ClusteringSettings:
    """The ``segment.dbscan`` block: how each channel is clustered (see the module doc)."""

    method: Literal["dbscan", "surface", "hdbscan"] = setting("surface")
    eps: Literal["auto", "knee"] | float = setting("auto", gt=0)  # metres, or a rule
    eps_scale: float = setting(1.0, gt=0)  # multiplies an "auto" / "knee" eps
    min_samples: int = setting(10, ge=1)
    surface_rings: Literal["auto"] | int = setting(SURFACE_RINGS, ge=1)
    surface_radius: Literal["eps"] | float | None = setting(None, gt=0)
    surface_core: bool = setting(SURFACE_CORE)
    whole_pieces: bool = setting(True)
    noise: Literal["attach", "keep", "drop"] = setting("attach")

    def check(self) -> tuple[str, str] | None:
        """The core rule is mesh-only: it takes no ``surface_radius``."""
        if self.surface_core and self.surface_radius is not None:
            return "surface_core", "false with a surface_radius (the core rule is mesh-only)"
        return None


def _channel_eps(points: np.ndarray, eps: float | str, min_samples: int, eps_scale: float) -> float:
    if eps == "auto":
        return spacing_eps(points, min_samples) * eps_scale
    if eps == "knee":
        return knee_eps(points, min_samples) * eps_scale
    return float(eps)


def _resolve_noise(points: np.ndarray, labels: np.ndarray, noise: str) -> np.ndarray:
    """Noise of one channel dropped, kept as one more cluster, or attached to the nearest clustered point."""
    out = labels.copy()
    is_noise = labels == NOISE
    if noise == "drop" or not is_noise.any():
        return out
    clustered = np.flatnonzero(~is_noise)
    if noise == "keep" or not len(clustered):  # nothing to attach to: the channel's noise is its one segment
        out[is_noise] = labels.max() + 1
        return out
    _, nearest = cKDTree(points[clustered]).query(points[is_noise])
    out[is_noise] = labels[clustered[nearest]]
    return out


def cluster_channels(
    xyz: np.ndarray,
    channels: np.ndarray,
    eps: float | str = "auto",
    min_samples: int = 10,
    eps_scale: float = 1.0,
    *,
    method: str = "surface",
    noise: str = "attach",
    binding: np.ndarray | None = None,
    faces: np.ndarray | None = None,
    vertices: np.ndarray | None = None,
    surface_radius: float | str | None = None,
    surface_rings: int | str = SURFACE_RINGS,
    whole_pieces: bool = True,
    surface_core: bool = SURFACE_CORE,
    source: str = PARAMS_SOURCE,
) -> ClusterResult:
    """Cluster every channel with ``method``, then resolve its noise with ``noise`` (see the module doc)."""
    given = {"eps": eps, "min_samples": min_samples, "eps_scale": eps_scale, "method": method, "noise": noise}
    given |= {"surface_radius": surface_radius, "surface_rings": surface_rings}
    given |= {"whole_pieces": whole_pieces, "surface_core": surface_core}
    from_mapping(ClusteringSettings, given, source, "segment.dbscan")
    xyz = np.asarray(xyz, dtype=np.float64)
    channels = np.asarray(channels)
    adjacency = None
    if binding is not None and faces is not None:
        binding = np.asarray(binding, dtype=np.int64)
        faces = np.asarray(faces, dtype=np.int64)
        if len(binding) != len(xyz):
            raise AvatarInputError(None, "binding_0", f"expected one binding per Gaussian ({len(xyz)}), found {len(binding)}")
        if len(binding) and (binding.min() < 0 or binding.max() >= len(faces)):
            raise AvatarInputError(None, "binding_0", f"expected face indices in 0..{len(faces) - 1} (the rig's faces)")
        adjacency = face_adjacency(faces, int(np.asarray(vertices).shape[0]) if vertices is not None else None)
    if method == "surface":
        if adjacency is None or (surface_rings == "auto" and vertices is None):
            log.info("surface clustering needs a rig and a binding (plain 3DGS has neither): falling back to dbscan")
            method = "dbscan"
        elif surface_rings == "auto":
            centres = np.asarray(vertices, dtype=np.float64)[faces].mean(axis=1)
            step = face_step(faces, vertices, adjacency)
    cluster = np.full(len(xyz), NOISE, dtype=np.int32)
    was_noise = np.ones(len(xyz), dtype=bool)
    on_piece = np.zeros(len(xyz), dtype=bool)
    if whole_pieces and adjacency is not None:
        piece_of_face, main = mesh_pieces(adjacency)
        piece = piece_of_face[binding]
        on_piece = piece != main
    used: dict[int, float] = {}
    reach: dict[int, int] = {}
    for channel in np.unique(channels):
        members = np.flatnonzero((channels == channel) & ~on_piece)
        points = xyz[members]
        labels = np.full(len(members), NOISE, dtype=np.int32)
        radius = None
        if len(members) > min_samples:
            if method == "surface":
                if surface_radius is not None:
                    radius = (
                        _channel_eps(points, eps, min_samples, eps_scale) if surface_radius == "eps" else float(surface_radius)
                    )
                rings = auto_rings(centres[binding[members]], min_samples, step) if surface_rings == "auto" else surface_rings
                reach[int(channel)] = int(rings)
                labels = surface_components(binding[members], adjacency, min_samples, int(rings), points, radius, surface_core)
            elif method == "hdbscan":
                labels = HDBSCAN(min_cluster_size=min_samples, copy=True).fit_predict(points).astype(np.int32)
            else:
                radius = _channel_eps(points, eps, min_samples, eps_scale)
                labels = DBSCAN(eps=radius, min_samples=min_samples).fit_predict(points).astype(np.int32)
        if radius is not None:
            used[int(channel)] = radius
        was_noise[members] = labels == NOISE
        cluster[members] = _resolve_noise(points, labels, noise)
        log.info(
            "channel %d: %d Gaussians, %s%s%s -> %d clusters, %.1f%% noise (%s)",
            channel,
            len(members),
            method,
            f" {reach[int(channel)]} rings" if int(channel) in reach else "",
            "" if radius is None else f" eps {radius:.5f} ({eps if isinstance(eps, str) else 'fixed'})",
            labels.max() + 1 if len(labels) else 0,
            100 * np.mean(labels == NOISE) if len(labels) else 0.0,
            noise,
        )
    filed = np.asarray(channels).copy()
    if on_piece.any():
        _keep_pieces_whole(cluster, filed, was_noise, piece, on_piece)
    return ClusterResult(cluster, used, was_noise, method, reach, filed)


def _keep_pieces_whole(
    cluster: np.ndarray, filed: np.ndarray, was_noise: np.ndarray, piece: np.ndarray, on_piece: np.ndarray
) -> None:
    """Each separate piece of the mesh (eyeballs, teeth) becomes one segment, whatever the channels (arrays changed in place).

    Its Gaussians were left out of the channels' clustering; they are filed under the piece's majority
    channel with a fresh cluster id there, and are no noise.
    """
    for p in np.unique(piece[on_piece]):
        members = np.flatnonzero(piece == p)
        values, counts = np.unique(filed[members], return_counts=True)
        channel = values[np.argmax(counts)]
        new_id = int(cluster[filed == channel].max(initial=NOISE)) + 1
        filed[members] = channel
        cluster[members] = new_id
        was_noise[members] = False
        log.info("mesh piece %d: %d Gaussians kept whole as one segment of channel %d", p, len(members), channel)
