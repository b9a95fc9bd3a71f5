"""The visibility graph's shortest routes against a brute-force visibility graph (networkx Dijkstra).

:meth:`rip_opt.informative.geodesic.VisibilityGraph.routes` tests only the segments whose line supports
the domain's boundary at the vertex (the last corner of a taut path); the reference below joins every
pair of vertices, the source and the goals that the domain covers, with no such reduction, and finds the
shortest paths with networkx.  Lengths must agree to rounding and every route must be a polyline in the
domain from the source to its goal whose length is the one reported.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, box

from rip_opt.informative.geodesic import VisibilityGraph
from rip_opt.reactive.random_worlds import random_world


def _region(seed: int) -> shapely.Polygon | shapely.MultiPolygon:
    """A 10 m square minus a random world's obstacles, each grown by 0.25 m (walls, pockets, gaps)."""
    world = random_world(seed, n_polygons=4, n_convex=2, max_tries=20000)
    blocked = shapely.unary_union([g.buffer(0.25, quad_segs=2) for g in world.obstacles])
    return box(0.0, 0.0, 10.0, 10.0).difference(blocked)


def _reference_lengths(graph: VisibilityGraph, source: np.ndarray, goals: np.ndarray) -> np.ndarray:
    nodes = [tuple(v) for v in graph.vertices] + [tuple(source)] + [tuple(g) for g in goals]
    g = nx.Graph()
    g.add_nodes_from(range(len(nodes)))
    for i, j in itertools.combinations(range(len(nodes)), 2):
        a, b = nodes[i], nodes[j]
        if a == b or graph.domain.covers(LineString([a, b])):
            g.add_edge(i, j, weight=math.dist(a, b))
    start = len(graph.vertices)
    dist = nx.single_source_dijkstra_path_length(g, start)
    return np.array([dist.get(start + 1 + k, math.inf) for k in range(len(goals))])


@pytest.mark.parametrize("seed", [300, 301, 302, 303])
def test_routes_are_the_shortest_paths_of_the_full_visibility_graph(seed: int) -> None:
    graph = VisibilityGraph(_region(seed))
    assert graph.usable
    rng = np.random.default_rng(seed)
    inside = []
    while len(inside) < 13:
        p = rng.uniform(0.0, 10.0, 2)
        if graph.domain.covers(Point(p)):
            inside.append(p)
    source, goals = inside[0], np.array(inside[1:])
    routes, lengths = graph.routes(source, goals)
    reference = _reference_lengths(graph, source, goals)
    np.testing.assert_allclose(lengths, reference, rtol=1e-9, atol=1e-9)
    for route, length, goal in zip(routes, lengths, goals, strict=True):
        if not math.isfinite(length):
            assert route is None
            continue
        assert route is not None
        np.testing.assert_array_equal(route[0], source)
        np.testing.assert_array_equal(route[-1], goal)
        assert graph.domain.covers(LineString(route))
        assert sum(math.dist(a, b) for a, b in itertools.pairwise(route)) == pytest.approx(length, rel=1e-12)
