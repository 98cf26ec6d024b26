"""Clustering over the mesh surface: Gaussians of one channel joined through the triangles they are bound to.

One step on the mesh joins two faces that share a vertex. Two Gaussians of a channel are neighbours
when their bound faces are at most ``rings`` steps apart (optionally also only when they lie within
a radius in space); the connected components of that graph
(:func:`scipy.sparse.csgraph.connected_components`) are the clusters. Parts that touch in space but
not on the mesh (the two lips across the mouth slit, an eyeball and its lids) stay apart.

``rings="auto"`` follows the channel's own density on the surface, as eps ``auto`` does in space:
``ceil(d / s)``, where ``d`` is the median distance from a Gaussian's anchor (the centre of its bound
face) to its ``min_samples``-th nearest anchor in the channel and ``s`` the median distance between
the centres of neighbouring faces. A channel with several Gaussians on every face gets 1 (faces that
touch), one Gaussian per vertex in a speckled channel (LAM heads) about 2, a sparse channel more.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from sklearn.neighbors import NearestNeighbors

NOISE = -1  # the cluster id of a Gaussian in no cluster (segment.cluster and the rest import it from here)
MAX_AUTO_RINGS = 32  # a channel too sparse for more is left to its noise rule


def face_adjacency(faces: np.ndarray, num_vertices: int | None = None) -> sparse.csr_matrix:
    """Boolean (F, F) matrix: faces that are the same or share at least one vertex (one step)."""
    faces = np.asarray(faces, dtype=np.int64)
    num_faces = len(faces)
    num_vertices = int(faces.max()) + 1 if num_vertices is None and faces.size else int(num_vertices or 0)
    incidence = sparse.csr_matrix(
        (np.ones(faces.size, dtype=np.int32), (np.repeat(np.arange(num_faces), 3), faces.ravel())),
        shape=(num_faces, num_vertices),
    )
    return (incidence @ incidence.T).astype(bool).tocsr()


def face_reach(adjacency: sparse.csr_matrix, sources: np.ndarray, rings: int) -> sparse.csr_matrix:
    """Boolean (len(sources), F) matrix: the faces at most ``rings`` steps from each source face."""
    step = adjacency.astype(np.int32)
    reach = step[sources]
    for _ in range(rings - 1):
        reach = (reach @ step).astype(bool).astype(np.int32)
    return reach.astype(bool).tocsr()


def face_step(faces: np.ndarray, vertices: np.ndarray, adjacency: sparse.csr_matrix) -> float:
    """Median distance between the centres of neighbouring faces: the length of one step on the mesh."""
    centres = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)].mean(axis=1)
    pairs = sparse.triu(adjacency, k=1).tocoo()
    if not pairs.nnz:
        return 1.0
    return float(np.median(np.linalg.norm(centres[pairs.row] - centres[pairs.col], axis=1))) or 1.0


def auto_rings(anchors: np.ndarray, min_samples: int, step: float) -> int:
    """Rings for one channel: its median ``min_samples``-th-neighbour distance between anchors, in steps, rounded up."""
    if len(anchors) <= 1:
        return 1
    k = min(min_samples, len(anchors))
    distances = cKDTree(anchors).query(anchors, k=k)[0]
    kth = distances[:, -1] if distances.ndim == 2 else distances
    return int(min(max(1, math.ceil(float(np.median(kth)) / step)), MAX_AUTO_RINGS))


def mesh_pieces(adjacency: sparse.csr_matrix) -> tuple[np.ndarray, int]:
    """Connected piece of every face of the whole mesh (head, each eyeball, teeth ...) and the largest piece's id."""
    _, piece = connected_components(adjacency, directed=False)
    return piece.astype(np.int64), int(np.bincount(piece).argmax())


def _surface_dbscan(near: sparse.csr_matrix, counts: np.ndarray, min_samples: int) -> np.ndarray:
    """DBSCAN with neighbourhoods on the mesh: a cluster id (or -1) per used face.

    A face is *core* when the faces within reach hold at least ``min_samples`` Gaussians of the channel
    (its own included); core faces within reach of each other form clusters; a face that is not core
    joins a core face in its reach (the one with the most Gaussians), else its Gaussians are noise.
    """
    reach = near.astype(np.int32).tocsr()
    core = np.asarray(reach @ counts).ravel() >= min_samples
    labels = np.full(len(counts), NOISE, dtype=np.int64)
    cores = np.flatnonzero(core)
    if not len(cores):
        return labels
    _, components = connected_components(reach[cores][:, cores], directed=False)
    labels[cores] = components
    border = np.flatnonzero(~core)
    to_core = reach[border][:, cores].multiply(counts[cores][None, :]).tocsr()
    has = np.diff(to_core.indptr) > 0
    best = np.asarray(to_core[has].argmax(axis=1)).ravel()
    labels[border[has]] = components[best]
    return labels


def _relabel_by_size(labels: np.ndarray, min_size: int) -> np.ndarray:
    """Components as 0..n-1, largest first (ties by first member); those under ``min_size`` (and -1) are noise."""
    ids, first, counts = np.unique(labels, return_index=True, return_counts=True)
    order = np.lexsort((first, -counts))
    new = np.full(len(ids), NOISE, dtype=np.int32)
    kept = order[(counts[order] >= min_size) & (ids[order] >= 0)]
    new[kept] = np.arange(len(kept), dtype=np.int32)
    return new[np.searchsorted(ids, labels)]


def surface_components(
    binding: np.ndarray,
    adjacency: sparse.csr_matrix,
    min_size: int,
    rings: int = 1,
    xyz: np.ndarray | None = None,
    radius: float | None = None,
    core: bool = False,
) -> np.ndarray:
    """Cluster id per Gaussian of one channel: connected components of bound faces at most ``rings`` steps apart.

    Without ``radius`` every Gaussian of a face is in its face's component; with it, two Gaussians
    are joined only if their faces are close enough on the mesh *and* they are within ``radius`` of
    each other in ``xyz``. Components with fewer than ``min_size`` Gaussians are noise. ``core``: DBSCAN
    over the mesh instead (see :func:`_surface_dbscan`): thin bridges between two parts no longer join them.
    """
    binding = np.asarray(binding, dtype=np.int64)
    if not len(binding):
        return np.empty(0, dtype=np.int32)
    used, face_of = np.unique(binding, return_inverse=True)
    near = face_reach(adjacency, used, rings)[:, used]  # (U, U): used faces within reach of each other
    if core:
        if radius is not None:
            raise ValueError("surface_components: the core rule works on the mesh alone (no radius)")
        return _relabel_by_size(_surface_dbscan(near, np.bincount(face_of), min_size)[face_of], 1)
    if radius is None:
        _, face_labels = connected_components(near, directed=False)
        return _relabel_by_size(face_labels[face_of], min_size)
    if xyz is None:
        raise ValueError("surface_components: a radius needs the Gaussians' positions")
    pairs = NearestNeighbors(radius=radius).fit(xyz).radius_neighbors_graph(xyz, mode="connectivity").tocoo()
    linked = np.asarray(near[face_of[pairs.row], face_of[pairs.col]]).ravel()
    graph = sparse.coo_matrix(
        (np.ones(int(linked.sum()), dtype=np.int8), (pairs.row[linked], pairs.col[linked])), shape=(len(binding),) * 2
    )
    _, labels = connected_components(graph.tocsr(), directed=False)
    return _relabel_by_size(labels, min_size)
