"""The lower bound's geometry against independent references: the reduced geodesic graph against a full
visibility graph, the reach over-approximation and the hidden regions against random collision-free paths,
and a shared BoundCache against brute force over U^F."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from random_paths import random_free_path

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError
from rip_opt.informative import evaluate_paths, path_cost
from rip_opt.informative.lower_bound import BoundCache, BoundModel, build_domain, lower_bound
from rip_opt.informative.model import build_world
from rip_opt.world import PolygonObstacle, Workspace

ROOM = ((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0))
RADIUS = 0.2
STEP = 0.5


def _wall(name: str, centre: np.ndarray, length: float, thick: float, angle: float) -> PolygonObstacle:
    d = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-d[1], d[0]])
    corners = [centre + sa * 0.5 * length * d + sb * 0.5 * thick * n for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return PolygonObstacle(name, tuple((float(p[0]), float(p[1])) for p in corners))


def _world(seed: int):
    """A room with 1–3 random walls, a free start on the left and 1–2 objects on the right."""
    rng = np.random.default_rng([18, 77, seed])
    while True:
        walls = tuple(_wall(f"w{k}", np.array([rng.uniform(1.5, 3.5), rng.uniform(0.8, 3.2)]), rng.uniform(0.6, 1.8),
                            rng.uniform(0.06, 0.2), rng.uniform(0, math.pi)) for k in range(int(rng.integers(1, 4))))
        ws = Workspace(ROOM, walls)
        n_obj = int(rng.integers(1, 3))
        means = np.column_stack([rng.uniform(3.8, 4.6, n_obj), rng.uniform(0.5, 3.5, n_obj)])
        a = rng.normal(size=(2 * n_obj, 2 * n_obj))
        cov = 0.05 * np.eye(2 * n_obj) + 0.05 * a @ a.T
        belief = Belief(tuple(f"m{j}" for j in range(n_obj)), means, 0.5 * (cov + cov.T))
        camera = Camera(float(rng.uniform(1.2, 2.2)), 0.05, 0.1)
        world = build_world(ws, (), RADIUS, belief, dict.fromkeys(belief.names, 0.1), 0, False)
        start = np.array([rng.uniform(0.4, 1.2), rng.uniform(0.4, 3.6)])
        if world.tree_space.contains(start[None])[0]:
            return ws, start, belief, camera, world, rng


def _full_graph_distances(domain, nodes: np.ndarray) -> np.ndarray:
    """Dijkstra from node 0 over every pair of nodes whose segment the domain covers (no pruning)."""
    n = nodes.shape[0]
    weight = np.full((n, n), math.inf)
    for p in range(n):
        for q in range(p + 1, n):
            if shapely.covers(domain, shapely.LineString([nodes[p], nodes[q]])):
                weight[p, q] = weight[q, p] = float(np.hypot(*(nodes[p] - nodes[q])))
    dist = np.full(n, math.inf)
    dist[0] = 0.0
    todo = set(range(n))
    while todo:
        u = min(todo, key=lambda k: dist[k])
        if not math.isfinite(dist[u]):
            break
        todo.remove(u)
        dist = np.minimum(dist, dist[u] + weight[u])
    return dist


@pytest.mark.parametrize("seed", range(6))
def test_reduced_geodesic_graph_gives_the_full_graphs_distances(seed: int) -> None:
    """The bound's geodesic distances to the vertices of D (edges kept only where they support D's boundary)
    equal Dijkstra over the complete visibility graph of the same vertices."""
    ws, start, belief, camera, world, _ = _world(seed)
    model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, STEP)
    assert model.geodesic
    dom = build_domain(ws.boundary_geometry, list(world.obstacle_geometries), RADIUS)
    reference = _full_graph_distances(dom.domain, model.nodes)
    finite = np.isfinite(reference)
    assert np.array_equal(finite, np.isfinite(model.node_dist))
    assert np.allclose(model.node_dist[finite], reference[finite], rtol=1e-12, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), path_seed=st.integers(0, 10_000))
def test_reach_and_visibility_contain_every_random_path(seed: int, path_seed: int) -> None:
    """Every waypoint w(i) of a random collision-free path with moves ≤ step lies in Vis(v) ∩ B(v, i δ − g(v)) for
    some node v (the reach over-approximation), and each reading it takes is at most the bound's ā_j(i)."""
    ws, start, belief, camera, world, _ = _world(seed % 40)
    model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, STEP)
    rng = np.random.default_rng(path_seed)
    path = random_free_path(rng, start, world.tree_space, STEP, 12, drift=0.6, shortest=0.3)
    assert np.max(np.hypot(*np.diff(path, axis=0).T)) <= STEP + 1e-12
    readings = model.readings(path.shape[0] - 1)
    seen = camera.visibility(path, belief.mean, world.sight)
    wanted = {0} if belief.is_block_diagonal else set(range(belief.n_objects))
    for i, w in enumerate(path):
        slack = i * STEP - model.node_dist - np.hypot(*(model.nodes - w).T)
        inside = [k for k in np.flatnonzero(slack >= -1e-9)
                  if model.hidden[k] is not None and not model.hidden[k].contains(shapely.Point(*w))]
        assert inside, (seed, path_seed, i)
        for j in np.flatnonzero(seen[i]):
            if j in wanted:
                a = 1.0 / (camera.sigma0 + camera.kappa * float(np.hypot(*(w - belief.mean[j])))) ** 2
                assert a <= readings[i, j] * (1 + 1e-9), (seed, path_seed, i, j)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), u=st.floats(0, 1), v=st.floats(0, 1))
def test_hidden_regions_hold_only_hidden_points(seed: int, u: float, v: float) -> None:
    """A point of a node's hidden region (convex-hull shadows, shadow polygons, own wedges) cannot be joined to
    the node by a segment that stays in D (checked with shapely on D itself)."""
    ws, start, belief, camera, world, rng = _world(seed % 40)
    model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, STEP)
    dom = build_domain(ws.boundary_geometry, list(world.obstacle_geometries), RADIUS)
    ks = [k for k in range(model.nodes.shape[0]) if model.hidden[k] is not None and not model.hidden[k].is_empty]
    k = ks[int(u * (len(ks) - 1))]
    hidden = model.hidden[k]
    x0, y0, x1, y1 = hidden.bounds
    pts = np.column_stack([x0 + (x1 - x0) * rng.uniform(size=400), y0 + (y1 - y0) * rng.uniform(size=400)])
    pts = pts[np.asarray(shapely.contains_xy(hidden, pts[:, 0], pts[:, 1]))]
    pts = pts[np.asarray(shapely.contains_xy(dom.domain, pts[:, 0], pts[:, 1]))]  # points of D off the blockers
    if pts.size == 0:
        return
    lines = shapely.linestrings(np.stack([np.broadcast_to(model.nodes[k], pts.shape), pts], axis=1))
    assert not np.any(shapely.covers(dom.domain, lines)), (seed, k, v)


def _lattice_optimum(start, belief, camera, world, eps, horizon=4):
    moves = np.vstack([STEP * np.column_stack([np.cos(a), np.sin(a)]) for a in [np.pi * np.arange(8) / 4]]
                      + [np.zeros((1, 2))])
    import itertools

    best = math.inf
    for length in range(horizon + 1):
        seqs = (np.array(list(itertools.product(range(9), repeat=length)), dtype=int) if length
                else np.zeros((1, 0), dtype=int))
        paths = start + np.concatenate([np.zeros((seqs.shape[0], 1, 2)), np.cumsum(moves[seqs], axis=1)], axis=1)
        if length:
            a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
            ok = world.tree_space.segments_free(a, b) | np.all(a == b, axis=1)
            paths = paths[np.all(ok.reshape(paths.shape[0], -1), axis=1)]
        dets = evaluate_paths(paths, belief, 0, camera, world.sight)
        cost = np.asarray(path_cost(dets))
        feasible = dets[:, -1] <= eps
        if np.any(feasible):
            best = min(best, float(cost[feasible].min()))
    return best


def test_a_shared_cache_reuses_the_domain_and_stays_below_brute_force() -> None:
    """One BoundCache across starts, beliefs and steps in one workspace: the domain is built once, every bound
    equals the uncached one and stays below the brute-force optimum over U^F (F ≤ 3)."""
    ws, _, belief, camera, world, rng = _world(3)
    cache = BoundCache()
    checked = 0
    for trial in range(12):
        start = np.array([rng.uniform(1.8, 3.2), rng.uniform(0.4, 3.6)])
        if not world.tree_space.contains(start[None])[0]:
            continue
        mean = belief.mean + rng.normal(scale=0.1, size=belief.mean.shape)
        moved = Belief(belief.names, mean, belief.covariance)
        step = STEP if trial % 2 == 0 else 0.7
        kw = dict(workspace=ws, camera=camera, robot_radius=RADIUS, object_radii=dict.fromkeys(belief.names, 0.1),
                  step=step, objects_as_obstacles=False)
        probe = lower_bound(start, moved, 0, epsilon=1e-12, **kw, max_depth=0)
        if probe.per_step.size == 0:
            continue
        w = build_world(ws, (), RADIUS, moved, dict.fromkeys(belief.names, 0.1), 0, False)
        eps_opt = _lattice_optimum(start, moved, camera, w, eps=math.inf, horizon=0)
        eps = 0.9 * eps_opt
        cached = lower_bound(start, moved, 0, epsilon=eps, cache=cache, **kw)
        plain = lower_bound(start, moved, 0, epsilon=eps, **kw)
        assert cached.value == plain.value and cached.horizon == plain.horizon
        if step == STEP and cached.finite and cached.horizon is not None and cached.horizon <= 3:
            assert cached.value <= _lattice_optimum(start, moved, camera, w, eps, horizon=3) * (1 + 1e-9)
            checked += 1
    assert cache.misses == 1 and cache.hits >= 5
    assert checked >= 2


def test_cache_rejects_a_non_positive_size() -> None:
    with pytest.raises(PlanningError, match="max_entries"):
        BoundCache(0)


def _l_world(seed: int):
    """A room with 1–2 random L-shaped walls (non-convex blockers of D) leaving a free point on the left."""
    rng = np.random.default_rng([18, 91, seed])
    while True:
        walls = []
        for k in range(int(rng.integers(1, 3))):
            c = np.array([rng.uniform(1.6, 3.4), rng.uniform(1.0, 3.0)])
            a, b, t = rng.uniform(0.6, 1.2), rng.uniform(0.6, 1.2), rng.uniform(0.1, 0.2)
            ring = np.array([[0, 0], [a, 0], [a, t], [t, t], [t, b], [0, b]]) - np.array([a, b]) / 3
            angle = rng.uniform(0, 2 * math.pi)
            rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
            walls.append(PolygonObstacle(f"l{k}", tuple(map(tuple, (ring @ rot.T + c).tolist()))))
        ws = Workspace(ROOM, tuple(walls))
        belief = Belief(("m0",), np.array([[rng.uniform(3.8, 4.6), rng.uniform(0.5, 3.5)]]), 0.1 * np.eye(2))
        world = build_world(ws, (), RADIUS, belief, {"m0": 0.1}, 0, False)
        start = np.array([rng.uniform(0.4, 1.0), rng.uniform(0.4, 3.6)])
        if world.tree_space.contains(start[None])[0]:
            return ws, world, rng


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_non_convex_blockers_cast_their_pieces_shadows(seed: int) -> None:
    """L-shaped walls: every node's hidden region holds only points no segment in D joins to the node, and it
    covers the edge-by-edge shadow polygons of the walls (``shadow_region``) inside the room, so splitting a
    blocker into convex pieces loses nothing of what the node cannot see."""
    from rip_opt.informative.bound_geometry import _hidden_from
    from rip_opt.informative.visibility import shadow_region

    ws, world, rng = _l_world(seed % 50)
    dom = build_domain(ws.boundary_geometry, list(world.obstacle_geometries), RADIUS)
    assert dom.usable and not all(dom.convex) and any(dom.pieces)
    room = shapely.Polygon(ROOM)
    for k in rng.choice(dom.vertices.shape[0], size=min(4, dom.vertices.shape[0]), replace=False).tolist():
        node = dom.vertices[k]
        hidden = dom.hidden_at(np.array([k]))[0]
        gap = np.asarray(shapely.distance(np.asarray(dom.blockers, dtype=object), shapely.Point(*node)))
        far = [b for b, c, g in zip(dom.blockers, dom.convex, gap, strict=True) if not c and g > 1e-6]
        if far:
            edgewise = shadow_region(node, far, dom.depth)
            assert edgewise is not None
            assert edgewise.intersection(room).difference(hidden.buffer(1e-7)).area < 1e-9, (seed, k)
        old = _hidden_from(node, dom.blockers, dom.convex, dom.depth, RADIUS)  # without the pieces
        assert old.intersection(room).difference(hidden.buffer(1e-7)).area < 1e-9, (seed, k)
        if hidden.intersection(room).is_empty:
            continue
        x0, y0, x1, y1 = hidden.intersection(room).bounds
        pts = np.column_stack([rng.uniform(x0, x1, 300), rng.uniform(y0, y1, 300)])
        pts = pts[np.asarray(shapely.contains_xy(hidden, pts[:, 0], pts[:, 1]))]
        pts = pts[np.asarray(shapely.contains_xy(dom.domain, pts[:, 0], pts[:, 1]))]
        if pts.size:
            lines = shapely.linestrings(np.stack([np.broadcast_to(node, pts.shape), pts], axis=1))
            assert not np.any(shapely.covers(dom.domain, lines)), (seed, k)
