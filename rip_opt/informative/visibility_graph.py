"""Shortest paths in a polygonal domain: the visibility graph of its vertices and Dijkstra on it.

Shared by the certified lower bound (:mod:`rip_opt.informative.lower_bound`, geodesic reach of the robot)
and the geodesic seeds of the tree (:mod:`rip_opt.informative.geodesic`).

For a closed polygonal domain ``D`` (holes allowed) the shortest path between two points of ``D`` is a
polyline that turns only at vertices of ``D``, and at a vertex it wraps the boundary: the path leaves
the vertex along a line that *supports* ``D``'s boundary there (both ring neighbours of the vertex on one
side of it, or on it).  So the vertex-to-vertex edges needed are the segments ``[p, q] ⊆ D`` whose line
supports the boundary at their start (the *reduced* visibility graph); Dijkstra over them gives the
same distances as over the full graph, with far fewer segments tested against ``D``.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

__all__ = ["dijkstra", "ring_neighbours", "ring_vertices", "visibility_weights"]


def ring_vertices(geometry: BaseGeometry) -> list[np.ndarray]:
    """The vertices of every ring (exteriors and holes) of the polygons in ``geometry``, one array per ring."""
    out: list[np.ndarray] = []
    for part in getattr(geometry, "geoms", [geometry]):
        if isinstance(part, Polygon) and not part.is_empty:
            out.append(np.asarray(part.exterior.coords)[:-1, :2])
            out.extend(np.asarray(h.coords)[:-1, :2] for h in part.interiors)
    return out


def ring_neighbours(rings: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(prev, next)``: each vertex's two neighbours along its ring, stacked in the order of ``rings``."""
    if not rings:
        return np.zeros((0, 2)), np.zeros((0, 2))
    return (np.vstack([np.roll(v, 1, axis=0) for v in rings]),
            np.vstack([np.roll(v, -1, axis=0) for v in rings]))


def supports_at(at: np.ndarray, toward: np.ndarray, prev: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """Whether the line from ``at`` to ``toward`` leaves both ring neighbours of ``at`` on one side (or on it)."""
    d = toward - at
    c1 = d[:, 0] * (prev[:, 1] - at[:, 1]) - d[:, 1] * (prev[:, 0] - at[:, 0])
    c2 = d[:, 0] * (nxt[:, 1] - at[:, 1]) - d[:, 1] * (nxt[:, 0] - at[:, 0])
    scale = np.hypot(*d.T) * (np.hypot(*(prev - at).T) + np.hypot(*(nxt - at).T)) + 1e-300
    return c1 * c2 >= -1e-9 * scale * scale


def visibility_weights(domain: BaseGeometry, a_nodes: np.ndarray, b_nodes: np.ndarray,
                       rings: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """``(len(a), len(b))``: ``weight[p, q] = ‖a_p − b_q‖`` where ``D`` covers the segment (or ``a_p = b_q``),
    else ``inf``.  With ``rings`` (the ring neighbours of the vertices, ``a_nodes is b_nodes``) an edge
    ``p → q`` is kept only when its line supports ``D``'s boundary at ``p`` (the reduced visibility graph
    of the module docstring: the same Dijkstra distances)."""
    shapely.prepare(domain)
    same_set = a_nodes is b_nodes
    if same_set:
        i, j = np.triu_indices(a_nodes.shape[0], 1)
    else:
        i, j = (g.ravel() for g in np.meshgrid(np.arange(a_nodes.shape[0]), np.arange(b_nodes.shape[0]),
                                               indexing="ij"))
    a, b = a_nodes[i], b_nodes[j]
    forward = backward = np.ones(i.size, dtype=bool)
    if rings is not None and same_set:
        prev, nxt = rings
        forward = supports_at(a, b, prev[i], nxt[i])
        backward = supports_at(b, a, prev[j], nxt[j])
    same = np.all(np.abs(a - b) <= 1e-12, axis=1)
    ok = same.copy()
    test = ~same & (forward | backward)
    if np.any(test):
        lines = shapely.linestrings(np.stack([a[test], b[test]], axis=1))
        ok[test] = np.asarray(shapely.covers(domain, lines), dtype=bool)
    weight = np.full((a_nodes.shape[0], b_nodes.shape[0]), math.inf)
    length = np.hypot(*(a - b).T)
    if same_set:
        f, g = ok & (forward | same), ok & (backward | same)
        weight[i[f], j[f]] = length[f]
        weight[j[g], i[g]] = length[g]
        np.fill_diagonal(weight, 0.0)
    else:
        weight[i[ok], j[ok]] = length[ok]
    return weight


def dijkstra(weight: np.ndarray, initial: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortest distances over the dense edge-length matrix ``weight`` (``inf`` = no edge), every node
    starting at ``initial`` (``0`` for a source, its direct distance for nodes a source outside the graph
    sees, ``inf`` otherwise); and each node's predecessor (``−1``: reached directly from ``initial``)."""
    n = weight.shape[0]
    dist = np.array(initial, dtype=float, copy=True)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=bool)
    for _ in range(n):
        cand = np.where(done, math.inf, dist)
        u = int(np.argmin(cand))
        if not math.isfinite(cand[u]):
            break
        done[u] = True
        new = dist[u] + weight[u]
        better = new < dist
        dist[better] = new[better]
        pred[better] = u
    return dist, pred
