"""A global route for the robot (or the robot carrying an object) in the known + sensed map.

The reactive controller is convergent only under the separation assumptions of its paper; when a
drive stalls anyway (clutter of unknown obstacles and objects), the mission runner asks for a route:
A* (networkx) on an 8-connected grid of cell ``resolution`` whose nodes are free placements of the
moving disk and whose edges are collision-free segments (both checked with
:class:`~rip_opt.world.workspace.FreeSpace`), from the nearest free node to the start to the nearest
free node to the goal; then greedy shortcutting keeps only the waypoints a straight free segment cannot
skip.  The reactive controller follows the route's waypoints.
"""

from __future__ import annotations

import math

import numpy as np

from rip_opt.informative.shortcut import shortcut_path
from rip_opt.world.workspace import FreeSpace


def grid_route(free: FreeSpace, start: np.ndarray, goal: np.ndarray, resolution: float = 0.2,
               snap: float = 0.6) -> np.ndarray | None:
    """Waypoints ``(k, 2)`` from near ``start`` to ``goal`` through ``free``, or None when there is none.

    ``snap`` bounds how far start and goal may be from their nearest free grid node.
    """
    import networkx as nx  # imported on first use (import time of the package)

    if free.is_empty:
        return None
    xmin, ymin, xmax, ymax = free.region.bounds
    xs = np.arange(xmin, xmax + 1e-9, resolution)
    ys = np.arange(ymin, ymax + 1e-9, resolution)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    ok = free.contains(pts)
    index = -np.ones(pts.shape[0], dtype=int)
    index[ok] = np.arange(int(ok.sum()))
    nodes = pts[ok]
    if nodes.shape[0] == 0:
        return None
    shape = gx.shape
    graph = nx.Graph()
    graph.add_nodes_from(range(nodes.shape[0]))
    ij = np.argwhere(ok.reshape(shape))
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        ni, nj = ij[:, 0] + di, ij[:, 1] + dj
        inside = (ni >= 0) & (ni < shape[0]) & (nj >= 0) & (nj < shape[1])
        a = ij[inside]
        b_flat = ni[inside] * shape[1] + nj[inside]
        a_flat = a[:, 0] * shape[1] + a[:, 1]
        both = ok[b_flat]
        a_idx, b_idx = index[a_flat[both]], index[b_flat[both]]
        if a_idx.size == 0:
            continue
        clear = free.segments_free(nodes[a_idx], nodes[b_idx])
        weight = resolution * math.hypot(di, dj)
        graph.add_weighted_edges_from(zip(a_idx[clear].tolist(), b_idx[clear].tolist(),
                                          [weight] * int(clear.sum()), strict=True))
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    d_start = np.linalg.norm(nodes - start, axis=1)
    d_goal = np.linalg.norm(nodes - goal, axis=1)
    s, g = int(np.argmin(d_start)), int(np.argmin(d_goal))
    if d_start[s] > snap or d_goal[g] > snap:
        return None

    def heuristic(u: int, v: int) -> float:
        return float(np.linalg.norm(nodes[u] - nodes[v]))

    try:
        path = nx.astar_path(graph, s, g, heuristic=heuristic, weight="weight")
    except nx.NetworkXNoPath:
        return None
    route = [*nodes[path], goal]
    return shortcut(free, np.asarray(route))


def shortcut(free: FreeSpace, route: np.ndarray) -> np.ndarray:
    """Greedy shortcutting (:func:`rip_opt.informative.shortcut.shortcut_path`), without the first waypoint."""
    kept = shortcut_path(route, free)
    return kept[1:] if kept.shape[0] > 1 else route[-1:]
