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
from collections.abc import Mapping, Sequence

import numpy as np
from shapely.geometry import Point

from rip_opt.informative.shortcut import shortcut_path
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import FreeSpace, Workspace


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


def _same_component(free: FreeSpace, start: np.ndarray, goal: np.ndarray, snap: float) -> bool:
    """Whether ``start`` and ``goal`` lie (each within ``snap``) in one connected part of ``free``: a disk of the
    free space's radius can then move from one to the other."""
    if free.is_empty:
        return False
    parts = list(getattr(free.region, "geoms", [free.region]))

    def part_of(point: np.ndarray) -> set[int]:
        p = Point(float(point[0]), float(point[1]))
        return {k for k, g in enumerate(parts) if g.distance(p) <= snap}

    return bool(part_of(start) & part_of(goal))


def blocking_object(workspace: Workspace, fixed: Sequence[Obstacle], movable: Mapping[int, Sequence[Obstacle]],
                    body: float, start: np.ndarray, goal: np.ndarray, snap: float = 0.3) -> int | None:
    """The movable object that alone separates ``start`` from ``goal`` for a disk of radius ``body``.

    With ``F_b(O)`` the free space of the disk among obstacles ``O`` (the map ``fixed`` plus the disks of the
    movable objects, ``movable[j]``: where the robot estimates and where its scan saw object ``j``), the
    answer is the first ``j`` (in the order given, nearest first) such that ``start`` and ``goal`` are
    disconnected in ``F_b(O)`` and connected in ``F_b(O ∖ movable[j])``; None when they are connected with
    every object in place (nothing blocks) or no single object's removal connects them.  Connectivity is
    exact for the disk (connected parts of the shapely free region), so a door a disk fits through counts
    as open whatever a grid would make of it.
    """
    everything = [*fixed, *(o for disks in movable.values() for o in disks)]
    if _same_component(workspace.free_space(body, everything), start, goal, snap):
        return None
    for j in movable:
        rest = [*fixed, *(o for k, disks in movable.items() if k != j for o in disks)]
        if _same_component(workspace.free_space(body, rest), start, goal, snap):
            return j
    return None
