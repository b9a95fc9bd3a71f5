"""The certified lower bound (issue 18) against brute force over U^F, random continuous paths and hand cases."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from random_paths import random_free_path
from shapely.ops import nearest_points

from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativeTreePlanner, PlanStatus, evaluate_paths, path_cost
from rip_opt.informative.lower_bound import BoundModel, BoundStatus, lower_bound
from rip_opt.informative.model import build_world
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import PolygonObstacle, Workspace
from rip_opt.world.workspace import BUFFER_INFLATION

STEP = 0.5
MOVES = np.vstack([STEP * np.column_stack([np.cos(a), np.sin(a)]) for a in [np.pi * np.arange(8) / 4]]
                  + [np.zeros((1, 2))])
ROOM = ((0.0, 0.0), (4.5, 0.0), (4.5, 3.5), (0.0, 3.5))
RADIUS = 0.2


def _box(name: str, c: np.ndarray, w: float, h: float) -> PolygonObstacle:
    x, y = float(c[0]), float(c[1])
    return PolygonObstacle(name, ((x - w, y - h), (x + w, y - h), (x + w, y + h), (x - w, y + h)))


def _prior(rng: np.random.Generator, n: int, correlated: bool) -> np.ndarray:
    a = rng.normal(size=(2 * n, 2 * n))
    if correlated:
        cov = 0.05 * np.eye(2 * n) + 0.08 * a @ a.T
    else:
        cov = np.zeros((2 * n, 2 * n))
        for j in range(n):
            b = a[2 * j:2 * j + 2, 2 * j:2 * j + 2]
            cov[2 * j:2 * j + 2, 2 * j:2 * j + 2] = 0.05 * np.eye(2) + 0.1 * b @ b.T
    return 0.5 * (cov + cov.T)


def _all_paths(start: np.ndarray, length: int) -> np.ndarray:
    seqs = (np.array(list(itertools.product(range(MOVES.shape[0]), repeat=length)), dtype=int)
            if length else np.zeros((1, 0), dtype=int))
    return start + np.concatenate([np.zeros((seqs.shape[0], 1, 2)), np.cumsum(MOVES[seqs], axis=1)], axis=1)


def _free_paths(paths: np.ndarray, free) -> np.ndarray:
    if paths.shape[1] == 1:
        return np.ones(paths.shape[0], dtype=bool)
    a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
    ok = np.ones(a.shape[0], dtype=bool)
    moving = np.any(a != b, axis=1)
    keys, inverse = np.unique(np.round(np.hstack([a[moving], b[moving]]), 9), axis=0, return_inverse=True)
    ok[moving] = free.segments_free(keys[:, :2], keys[:, 2:])[inverse.reshape(-1)]
    return np.all(ok.reshape(paths.shape[0], -1), axis=1)


def _instance(seed: int, horizon: int = 4):
    """A small world (walls on odd seeds, correlated priors on seeds ≡ 2, 3 mod 4), ε reachable in ≤ horizon moves;
    returns everything plus J* and F* by brute force over U^{≤ horizon}."""
    rng = np.random.default_rng([7, seed])
    walls = seed % 2 == 1
    correlated = seed % 4 >= 2
    while True:
        start = np.array([rng.uniform(0.5, 1.2), rng.uniform(0.5, 3.0)])
        obstacles = ()
        if walls:
            count = int(rng.integers(1, 3))
            obstacles = tuple(_box(f"w{k}", np.array([rng.uniform(1.6, 2.8), rng.uniform(0.6, 2.9)]),
                                   rng.uniform(0.05, 0.15), rng.uniform(0.3, 0.9)) for k in range(count))
        ws = Workspace(ROOM, obstacles)
        n_obj = int(rng.integers(1, 4))
        means = np.column_stack([rng.uniform(2.6, 4.2, n_obj), rng.uniform(0.4, 3.1, n_obj)])
        belief = Belief(tuple(f"m{j}" for j in range(n_obj)), means, _prior(rng, n_obj, correlated))
        camera = Camera(float(rng.uniform(1.2, 2.2)), float(rng.uniform(0.02, 0.06)), float(rng.uniform(0.05, 0.15)))
        world = build_world(ws, (), RADIUS, belief, dict.fromkeys(belief.names, 0.1), 0, False)
        free = world.tree_space
        if not free.contains(start[None])[0]:
            continue
        levels = []
        for length in range(horizon + 1):
            paths = _all_paths(start, length)
            paths = paths[_free_paths(paths, free)]
            dets = evaluate_paths(paths, belief, 0, camera, world.sight)
            levels.append((dets[:, -1], np.asarray(path_cost(dets))))
        finals = [float(d.min()) for d, _ in levels]
        if not finals[horizon] < 0.7 * finals[0]:
            continue
        eps = float(np.sqrt(finals[horizon] * min(finals[horizon - 1], finals[0])))
        feasible = [(k, float(c[d <= eps].min())) for k, (d, c) in enumerate(levels) if np.any(d <= eps)]
        j_star = min(c for _, c in feasible)
        f_star = min(k for k, _ in feasible)
        return ws, start, belief, camera, eps, j_star, f_star, world


def _bound(ws, start, belief, camera, eps, step=STEP, objects_as_obstacles=False):
    return lower_bound(start, belief, 0, workspace=ws, camera=camera, robot_radius=RADIUS,
                       object_radii=dict.fromkeys(belief.names, 0.1), step=step, epsilon=eps,
                       objects_as_obstacles=objects_as_obstacles)


@pytest.mark.parametrize("block", range(6))
def test_bound_below_brute_force_optimum(block: int) -> None:
    """LB ≤ J* and F_min ≤ F* on 54 instances (with and without walls, block-diagonal and correlated priors)."""
    for seed in range(9 * block, 9 * block + 9):
        ws, start, belief, camera, eps, j_star, f_star, _ = _instance(seed)
        lb = _bound(ws, start, belief, camera, eps)
        assert lb.status is BoundStatus.FINITE, (seed, lb.reason)
        assert lb.value <= j_star * (1 + 1e-9), (seed, lb.value, j_star)
        assert lb.horizon is not None and lb.horizon <= f_star, (seed, lb.horizon, f_star)
        assert lb.value > 0
        # the chord-reach tightening: never below the plain bound, still below the optimum
        tight = lower_bound(start, belief, 0, workspace=ws, camera=camera, robot_radius=RADIUS,
                            object_radii=dict.fromkeys(belief.names, 0.1), step=STEP, epsilon=eps,
                            objects_as_obstacles=False, tighten=True)
        assert lb.value * (1 - 1e-12) <= tight.value <= j_star * (1 + 1e-9), (seed, lb.value, tight.value, j_star)
        assert tight.horizon is not None and lb.horizon <= tight.horizon <= f_star, (seed, tight.horizon, f_star)


def test_per_step_bound_below_continuous_paths() -> None:
    """det Σ_i(k+1) ≥ L_k along random continuous paths with moves ≤ step (the refinement's paths), and
    LB ≤ J for feasible jittered copies of the brute-force optimum (moves shrunk to ≤ step)."""
    rng = np.random.default_rng(3)
    checked = 0
    for seed in range(12):
        ws, start, belief, camera, eps, _, f_star, world = _instance(seed)
        lb = _bound(ws, start, belief, camera, eps)
        free = world.tree_space
        k = lb.horizon
        paths = np.array([random_free_path(rng, start, free, STEP, k, drift=None, attempts=50) for _ in range(40)])
        dets = evaluate_paths(paths, belief, 0, camera, world.sight)
        assert np.all(dets[:, 1:] >= lb.per_step[None, :] * (1 - 1e-9)), seed
        # jittered optimal lattice paths
        best = None
        for length in range(f_star, 5):
            cand = _all_paths(start, length)
            cand = cand[_free_paths(cand, free)]
            d = evaluate_paths(cand, belief, 0, camera, world.sight)
            c = np.asarray(path_cost(d))
            ok = d[:, -1] <= eps
            if np.any(ok):
                row = int(np.argmin(np.where(ok, c, np.inf)))
                best = cand[row] if best is None or c[row] < best[1] else best
                break
        assert best is not None
        for _ in range(30):
            jitter = best + np.vstack([np.zeros((1, 2)), rng.normal(scale=0.03, size=(best.shape[0] - 1, 2))])
            moves = np.diff(jitter, axis=0)
            norm = np.maximum(np.linalg.norm(moves, axis=1, keepdims=True) / STEP, 1.0)
            jitter = start + np.vstack([np.zeros((1, 2)), np.cumsum(moves / norm, axis=0)])
            if not (np.all(free.contains(jitter)) and np.all(free.segments_free(jitter[:-1], jitter[1:]))):
                continue
            d = evaluate_paths(jitter[None], belief, 0, camera, world.sight)[0]
            if d[-1] <= eps:
                assert float(path_cost(d)) >= lb.value * (1 - 1e-9)
                checked += 1
    assert checked >= 20


def _planner(ws, camera, eps, **kw):
    params = TreePlannerParams(epsilon=eps, objects_as_obstacles=kw.pop("objects_as_obstacles", False), **kw)
    return InformativeTreePlanner(ws, camera, params, robot_radius=RADIUS, object_radii={"m0": 0.1, "m1": 0.1,
                                                                                         "m2": 0.1})


def test_planner_plans_never_beat_the_bound() -> None:
    """Every plan the tree returns costs at least LB, and carries LB and J/LB ≥ 1."""
    for seed in range(8):
        ws, start, belief, camera, eps, j_star, _, _ = _instance(seed)
        plan = _planner(ws, camera, eps, n_headings=8).plan(start, belief, "m0", seed=seed)
        assert plan.succeeded
        assert plan.cost >= plan.lower_bound * (1 - 1e-12)
        assert plan.certified_gap >= 1 - 1e-12
        lattice = _planner(ws, camera, eps, n_headings=8, geodesic_seeds=False).plan(start, belief, "m0", seed=seed)
        assert lattice.cost >= j_star * (1 - 1e-9)  # the brute force is the optimum over the tree's inputs
        assert plan.min_horizon is not None and plan.horizon >= plan.min_horizon


def default_tolerance() -> float:
    return TreePlannerParams().gap_tolerance


def test_open_room_bound_is_the_straight_path() -> None:
    """No obstacles, target ahead along heading 0, always in range: the straight run is optimal and equals LB."""
    ws = Workspace(((0.0, 0.0), (8.0, 0.0), (8.0, 4.0), (0.0, 4.0)))
    start, mu, sigma2 = np.array([1.0, 2.0]), np.array([5.0, 2.0]), 0.4
    camera = Camera(20.0, 0.05, 0.1)
    belief = Belief(("m0",), mu[None, :], sigma2 * np.eye(2))
    d = np.linalg.norm(mu - start) - STEP * np.arange(0, 4)
    info = np.cumsum(1.0 / (camera.sigma0 + camera.kappa * d) ** 2)
    dets = (1.0 / (1.0 / sigma2 + info)) ** 2
    eps = float(np.sqrt(dets[3] * dets[2]))  # reached after 3 moves, not after 2
    lb = _bound(ws, start, belief, camera, eps)
    assert lb.horizon == 3
    assert lb.value == pytest.approx(float(dets.sum()), rel=1e-9)
    default = _planner(ws, camera, eps).plan(start, belief, "m0")
    assert default.succeeded and default.certified_gap <= 1 + default_tolerance()
    plan = _planner(ws, camera, eps, gap_tolerance=0.0).plan(start, belief, "m0")
    assert plan.succeeded and plan.horizon == 3
    assert plan.cost == pytest.approx(float(dets.sum()), rel=1e-9)
    assert plan.certified_gap == pytest.approx(1.0, abs=1e-9)


def test_start_at_the_best_viewpoint_closed_form() -> None:
    """The start is the free point nearest to the target: staying is optimal, J* = Σ_k (σ²/(1 + (k+1) a σ²))²."""
    ws = Workspace(((0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)))
    mu, sigma2 = np.array([3.0, 2.0]), 0.3
    belief = Belief(("m0",), mu[None, :], sigma2 * np.eye(2))
    camera = Camera(3.0, 0.05, 0.1)
    world = build_world(ws, (), RADIUS, belief, {"m0": 0.1}, 0, True)
    _, near = nearest_points(shapely.Point(*mu), world.tree_space.region.boundary)
    start = np.array([near.x, near.y])
    assert world.tree_space.contains(start[None])[0]
    a = 1.0 / (camera.sigma0 + camera.kappa * np.linalg.norm(start - mu)) ** 2
    k = np.arange(0, 60)
    dets = (sigma2 / (1 + (k + 1) * a * sigma2)) ** 2
    eps = float(np.sqrt(dets[4] * dets[5]))  # five stays: F = 5
    closed = float(dets[:6].sum())
    lb = _bound(ws, start, belief, camera, eps, objects_as_obstacles=True)
    assert lb.horizon == 5
    assert lb.value == pytest.approx(closed, rel=1e-9)
    plan = _planner(ws, camera, eps, objects_as_obstacles=True).plan(start, belief, "m0")
    assert plan.succeeded
    assert plan.cost == pytest.approx(closed, rel=1e-9)
    assert np.allclose(plan.waypoints, start)


def test_closed_room_is_not_localisable() -> None:
    """Walls close the robot's room and the target is outside: LB = ∞ and the planner says so without searching."""
    walls = (PolygonObstacle("s", ((0.0, 0.0), (3.0, 0.0), (3.0, 0.1), (0.0, 0.1))),
             PolygonObstacle("n", ((0.0, 2.9), (3.0, 2.9), (3.0, 3.0), (0.0, 3.0))),
             PolygonObstacle("e", ((2.9, 0.0), (3.0, 0.0), (3.0, 3.0), (2.9, 3.0))))
    ws = Workspace(((0.0, 0.0), (7.0, 0.0), (7.0, 3.0), (0.0, 3.0)), walls)
    belief = Belief(("m0",), np.array([[5.0, 1.5]]), 0.3 * np.eye(2))
    camera = Camera(4.0, 0.05, 0.1)
    start = np.array([1.0, 1.5])
    lb = _bound(ws, start, belief, camera, 1e-4)
    assert lb.status is BoundStatus.INFEASIBLE and math.isinf(lb.value)
    plan = _planner(ws, camera, 1e-4).plan(start, belief, "m0")
    assert plan.status is PlanStatus.NOT_LOCALISABLE
    assert plan.status.provably_impossible and not plan.succeeded
    assert plan.iterations == 0
    # the same room with a door in the east wall: localisable
    door = (walls[0], walls[1], PolygonObstacle("e", ((2.9, 0.0), (3.0, 0.0), (3.0, 1.0), (2.9, 1.0))),
            PolygonObstacle("e2", ((2.9, 2.0), (3.0, 2.0), (3.0, 3.0), (2.9, 3.0))))
    lb_door = _bound(Workspace(ws.boundary, door), start, belief, camera, 1e-4)
    assert lb_door.finite


def test_depth_cap_below_the_certified_horizon_is_not_localisable() -> None:
    """front needs at least F_min moves (certified); a depth cap below it is provably infeasible, at it not."""
    import dataclasses

    from rip_opt.world import load_scenario

    scenario = load_scenario("front")
    belief = Belief.from_objects(scenario.objects)
    base = InformativeTreePlanner.for_scenario(scenario).plan(scenario.robot.start_pose, belief, "m1")
    f_min = base.min_horizon
    assert f_min is not None and 1 <= f_min <= base.horizon
    capped = InformativeTreePlanner.for_scenario(scenario, dataclasses.replace(scenario.planner, max_depth=f_min - 1))
    plan = capped.plan(scenario.robot.start_pose, belief, "m1")
    assert plan.status is PlanStatus.NOT_LOCALISABLE and plan.iterations == 0
    assert "max_depth" in plan.bound_reason


def _shortest_polyline(nodes: np.ndarray, free) -> list[int]:
    """Dijkstra from node 0 to node 1 over the segments between ``nodes`` that ``free`` accepts."""
    n = nodes.shape[0]
    i, j = np.triu_indices(n, 1)
    ok = free.segments_free(nodes[i], nodes[j])
    weight = np.full((n, n), math.inf)
    length = np.hypot(*(nodes[i] - nodes[j]).T)
    weight[i[ok], j[ok]] = weight[j[ok], i[ok]] = length[ok]
    dist, prev, done = np.full(n, math.inf), np.full(n, -1), np.zeros(n, dtype=bool)
    dist[0] = 0.0
    for _ in range(n):
        u = int(np.argmin(np.where(done, math.inf, dist)))
        done[u] = True
        better = dist[u] + weight[u] < dist
        dist[better], prev[better] = dist[u] + weight[u][better], u
    out, k = [1], 1
    while k != 0:
        k = int(prev[k])
        assert k >= 0, "no route around the walls"
        out.append(k)
    return out[::-1]


@pytest.mark.parametrize("seed", range(8))
def test_bound_below_paths_hugging_the_wall_ends(seed: int) -> None:
    """LB ≤ J and F_min ≤ F for a path that wraps the rounded ends of the walls 0.3 % of r off F's boundary, with
    moves ≤ step, then stays at a viewpoint: the tightest way round a corner.  A domain D whose obstacles
    reached beyond F's blocked set (e.g. polygons circumscribing the r-disks) would make g exceed this path's
    length and the bound its cost."""
    rng = np.random.default_rng([18, 4, seed])
    ws = Workspace(((0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)), tuple(
        _box(f"w{k}", np.array([2.0 + 1.2 * k, 1.0 + rng.uniform(-0.3, 0.3) + 2.0 * (k % 2)]),
             rng.uniform(0.04, 0.1), 1.1) for k in range(1 + seed % 2)))
    start = np.array([0.8, rng.uniform(0.4, 1.2)])
    mu = np.array([rng.uniform(4.6, 5.4), rng.uniform(0.4, 1.0)])
    cov = _prior(rng, 2, correlated=True)
    belief = Belief(("m0", "m1"), np.array([mu, [5.2, 3.4]]), cov)
    camera = Camera(float(rng.uniform(1.2, 2.0)), 0.05, 0.1)
    world = build_world(ws, (), RADIUS, belief, dict.fromkeys(belief.names, 0.1), 0, False)
    free = world.tree_space
    # F's blocked set is the obstacles grown by polygons circumscribing the r-disks (r · BUFFER_INFLATION)
    hug = RADIUS * BUFFER_INFLATION * (1 + 1e-3)
    ring_nodes = [np.asarray(o.geometry.buffer(hug, quad_segs=64).exterior.coords)[:-1]
                  for o in ws.obstacles]
    goal = mu  # the route is then a geodesic to the mean: its points are the nearest reachable ones
    nodes = np.vstack([start[None], goal[None], *ring_nodes])
    route = nodes[_shortest_polyline(nodes, free)]
    path, walked = [start], [0.0]
    for a, b in itertools.pairwise(route):
        pieces = max(1, math.ceil(float(np.hypot(*(b - a))) / STEP * (1 + 1e-9)))
        path += [a + (b - a) * (t / pieces) for t in range(1, pieces + 1)]
        walked += [walked[-1] + float(np.hypot(*(b - a))) * t / pieces for t in range(1, pieces + 1)]
    path += [goal] * 4
    waypoints = np.array(path)
    assert np.max(np.hypot(*np.diff(waypoints, axis=0).T)) <= STEP * (1 + 1e-12)
    assert np.all(free.segments_free(waypoints[:-1], waypoints[1:]))
    dets = evaluate_paths(waypoints[None], belief, 0, camera, world.sight)[0]
    eps = float(dets[-1]) * (1 + 1e-9)
    cost = float(np.asarray(path_cost(dets[None]))[0])
    lb = _bound(ws, start, belief, camera, eps)
    assert lb.status is BoundStatus.FINITE and lb.geodesic, lb.reason
    assert lb.value <= cost * (1 + 1e-9), (lb.value, cost)
    assert lb.horizon is not None and lb.horizon <= waypoints.shape[0] - 1
    # the reach itself: a waypoint at path length L that sees μ is no nearer to μ than the bound's d(L)
    seen = camera.visibility(waypoints, belief.mean, world.sight)[:, 0]
    for k in np.flatnonzero(seen[:len(walked)])[1:]:
        model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, walked[k])
        assert model.step_distances(np.array([1]))[0, 0] <= np.hypot(*(waypoints[k] - mu)) + 1e-9, k


def test_gap_percent_hides_only_rounding_below_the_bound() -> None:
    """A plan on the bound shows 0 % (not -0.00 %) when rounding puts J a hair below LB; a real shortfall shows."""
    import dataclasses

    ws = Workspace(ROOM, ())
    belief = Belief(("m0",), np.array([[3.5, 1.7]]), 0.2 * np.eye(2))
    camera = Camera(1.5, 0.05, 0.1)
    planner = InformativeTreePlanner(ws, camera, TreePlannerParams(epsilon=1e-3), robot_radius=RADIUS,
                                     object_radii={"m0": 0.1})
    plan = planner.plan(np.array([0.8, 1.7]), belief, "m0", seed=0)
    assert plan.succeeded
    assert dataclasses.replace(plan, lower_bound=plan.cost * (1 + 1e-12)).gap_percent == 0.0
    assert dataclasses.replace(plan, lower_bound=plan.cost * 1.01).gap_percent < -0.9
    assert dataclasses.replace(plan, lower_bound=plan.cost / 1.02).gap_percent == pytest.approx(2.0)
