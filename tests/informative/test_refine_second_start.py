"""The second start of the refinement (shortcut, resampling, the bound on moves before range;
docs/concepts/informative-planning.md#the-second-start).

References: shapely checks of the swept disk (a segment is free iff its buffer lies in the workspace
and off every obstacle), a brute-force greedy shortcut written with them, arc lengths measured on
the polyline, the triangle inequality (a straight run at full step is the fastest way into range),
and a covariance-form Kalman filter for the exact cost of the returned plan.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from test_refine_plan import ROBOT_R, collision_free, kalman_dets, plan_from_path, run_refine

from rip_opt.agent.routing import shortcut as route_shortcut
from rip_opt.belief import Belief, Camera
from rip_opt.errors import ParameterError
from rip_opt.informative.refine import RefinementRecord, RefineOutcome, resample_path, shortcut_path, steps_lower_bound
from rip_opt.informative.refine_instances import PlanningInstance
from rip_opt.params.refine import RefineParams
from rip_opt.world.workspace import FreeSpace, Workspace


def swept_free(a: np.ndarray, b: np.ndarray, boundary: shapely.Polygon, obstacles: list[shapely.Polygon]) -> bool:
    """The disk of radius ROBOT_R swept from a to b stays inside the boundary and off every obstacle."""
    swept = shapely.LineString([a, b]).buffer(ROBOT_R) if not np.allclose(a, b) else shapely.Point(a).buffer(ROBOT_R)
    return bool(boundary.contains(swept)) and not any(o.intersects(swept) for o in obstacles)


def brute_shortcut(path: np.ndarray, boundary: shapely.Polygon, obstacles: list[shapely.Polygon]) -> list[int]:
    """Indices of the greedy shortcut: from each kept vertex the farthest later vertex reachable in a straight line."""
    kept, i = [0], 0
    while i < len(path) - 1:
        i = max(j for j in range(i + 1, len(path)) if j == i + 1 or swept_free(path[i], path[j], boundary, obstacles))
        kept.append(i)
    return kept


def random_walk(rng: np.random.Generator, free: FreeSpace, start: np.ndarray, n: int) -> np.ndarray:
    path = [start]
    while len(path) < n:
        for _ in range(200):
            heading = rng.uniform(-0.6, 0.6)
            nxt = path[-1] + 0.5 * np.array([math.cos(heading), math.sin(heading)]) * rng.choice([1.0, 1.0, -0.3])
            if free.segments_free(path[-1][None], nxt[None])[0] and free.clearance(nxt[None])[0] > 1e-2:
                path.append(nxt)
                break
        else:
            break
    return np.array(path)


def test_shortcut_matches_brute_force_greedy_and_is_free_and_no_longer() -> None:
    rng = np.random.default_rng(11)
    boundary = shapely.box(0.0, 0.0, 12.0, 6.0)
    checked = shortcuts = 0
    for _ in range(8):
        obstacles = [shapely.Point(*rng.uniform([3.0, 1.0], [10.0, 5.0])).buffer(float(rng.uniform(0.3, 0.7)))
                     for _ in range(3)]
        free = FreeSpace(boundary, obstacles, ROBOT_R)
        start = np.array([1.0, float(rng.uniform(1.5, 4.5))])
        if not free.contains(start[None])[0]:
            continue
        path = random_walk(rng, free, start, 25)
        if len(path) < 5:
            continue
        short = shortcut_path(path, free, 1e-9)
        kept = brute_shortcut(path, boundary, obstacles)
        np.testing.assert_array_equal(short, path[kept])
        # without a clearance (the simulator's routes) the same greedy choice, and the route drops the start
        np.testing.assert_array_equal(shortcut_path(path, free), path[kept])
        np.testing.assert_array_equal(route_shortcut(free, path), path[kept[1:]])
        for a, b in itertools.pairwise(short):
            assert swept_free(a, b, boundary, obstacles)
        length = lambda p: float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))  # noqa: E731
        assert length(short) <= length(path) + 1e-12
        # a clearance demand can only keep more vertices (shorter jumps), never a path that is not free
        cautious = shortcut_path(path, free, 0.2)
        assert len(cautious) >= len(short)
        assert all(free.segments_free(cautious[:-1], cautious[1:]))
        if len(kept) < len(path):
            shortcuts += 1
        checked += 1
    assert checked >= 5 and shortcuts >= 3


def test_shortcut_in_an_open_field_is_the_chord() -> None:
    free = FreeSpace(shapely.box(0.0, 0.0, 10.0, 10.0), [], ROBOT_R)
    path = np.array([[1.0, 1.0], [2.0, 4.0], [5.0, 6.0], [8.0, 2.0]])
    np.testing.assert_array_equal(shortcut_path(path, free, 1e-3), path[[0, 3]])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=6),
       st.integers(1, 30), st.floats(0.1, 2.0))
def test_resampled_points_lie_on_the_polyline_at_equal_arc_steps_of_at_most_delta(
        vertices: list[tuple[float, float]], steps: int, delta: float) -> None:
    poly = np.array(vertices)
    arc = float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1)))
    if arc < 1e-6:
        return
    points = resample_path(poly, steps, delta)
    assert points.shape == (steps + 1, 2)
    line = shapely.LineString(poly)
    assert max(line.distance(shapely.Point(p)) for p in points) < 1e-9
    spacing = min(arc / steps, delta)
    assert np.all(np.linalg.norm(np.diff(points, axis=0), axis=1) <= spacing + 1e-9)
    np.testing.assert_allclose(points[0], poly[0], atol=1e-9)
    if steps * delta >= arc:
        np.testing.assert_allclose(points[-1], poly[-1], atol=1e-9)
    # point k lies at arc length k * spacing along the polyline (shapely's interpolation as the reference)
    expected = np.array([line.interpolate(min(k * spacing, arc)).coords[0] for k in range(steps + 1)])
    np.testing.assert_allclose(points, expected, atol=1e-7)


@settings(max_examples=80, deadline=None)
@given(st.floats(0.0, 30.0), st.floats(0.5, 5.0), st.floats(0.1, 1.0), st.floats(-math.pi, math.pi))
def test_steps_bound_is_the_straight_run_at_full_step(distance: float, rng_range: float, delta: float,
                                                      bearing: float) -> None:
    mu = np.array([3.0, -2.0])
    x0 = mu + distance * np.array([math.cos(bearing), math.sin(bearing)])
    bound = steps_lower_bound(x0, mu, rng_range, delta)
    # brute force: the straight run toward mu at full step; the first k with the waypoint in range
    k = 0
    while float(np.linalg.norm(x0 + (mu - x0) / max(distance, 1e-12) * min(k * delta, distance) - mu)) > rng_range \
            + 1e-9:
        k += 1
    assert bound == k or (bound == k + 1 and abs(distance - rng_range - k * delta) < 1e-8)


def dawdling_instance() -> tuple[PlanningInstance, np.ndarray]:
    """Open field, range 3 m, the object 10.2 m ahead; a tree-like path with a 3.5 m detour at 0.5 m steps."""
    workspace = Workspace(((0.0, 0.0), (20.0, 0.0), (20.0, 10.0), (0.0, 10.0)))
    mu = np.array([12.2, 5.0])
    belief = Belief.from_priors(["m1"], [mu], [[[0.3, 0.05], [0.05, 0.2]]])
    instance = PlanningInstance("dawdle", workspace, Camera(3.0), belief, np.array([2.0, 5.0]), ROBOT_R,
                                {"m1": 0.2}, "m1")
    poly = shapely.LineString([(2.0, 5.0), (4.0, 8.5), (8.0, 8.5), (12.2, 5.0)])
    points = [np.array(poly.interpolate(0.5 * k).coords[0]) for k in range(int(poly.length / 0.5) + 1)]
    end = next(k for k, p in enumerate(points) if np.linalg.norm(p - mu) <= 2.9)
    return instance, np.array(points[:end + 1])


def test_second_start_reaches_the_bound_the_tree_path_cannot() -> None:
    instance, path = dawdling_instance()
    mu = instance.belief.mean[0]
    bound = steps_lower_bound(path[0], mu, 3.0, 0.5)
    assert bound == 15 and path.shape[0] - 1 > bound + 3
    plan = plan_from_path(path, instance, 1e-3)
    assert plan.dets[-1] <= 1e-3
    only_first = RefinementRecord.of(run_refine(plan, instance, params=RefineParams(horizon_reduction=False)))
    out = run_refine(plan, instance)
    record = RefinementRecord.of(out)
    assert record.outcome is RefineOutcome.ACCEPTED and record.reduced_horizon and record.reduction_solves >= 1
    assert out.horizon == bound  # no path can enter the range in fewer moves
    assert only_first.candidate_horizon > bound  # the cells of the tree path alone keep it behind
    dets = kalman_dets(out.waypoints, instance)
    np.testing.assert_allclose(out.dets, dets, rtol=1e-8)
    assert dets[-1] <= 1e-3
    # out of range every term is the prior's det: J = bound * det Σ(0) + det after the one measurement
    assert out.cost == pytest.approx(bound * dets[0] + dets[-1], rel=1e-9)
    assert out.cost < only_first.candidate_cost < plan.cost
    assert collision_free(out.waypoints, instance)
    assert np.all(np.linalg.norm(np.diff(out.waypoints, axis=0), axis=1) <= 0.5 + 1e-6)
    assert record.candidate_log_det_cost_full < plan.log_det_cost


def test_reduction_parameters_are_validated() -> None:
    with pytest.raises(ParameterError, match="reduction_rounds"):
        RefineParams(reduction_rounds=0)
    with pytest.raises(ParameterError, match="horizon_reduction"):
        RefineParams(horizon_reduction="yes")  # type: ignore[arg-type]
