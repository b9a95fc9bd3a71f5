"""Behaviour of the informative tree planner on the built-in scenario and on hand-made worlds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rip_opt.belief import Belief, Camera
from rip_opt.errors import ParameterError, PlanningError, RipOptError
from rip_opt.informative import (
    GraspCircle,
    InformativeTreePlanner,
    PlanStatus,
    evaluate_path,
    evaluate_paths,
    grasp_point,
    path_cost,
)
from rip_opt.params import from_table
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import CircleObstacle, PolygonObstacle, SightChecker, Workspace, load_scenario


def _box(name, x0, y0, x1, y1):
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


@pytest.fixture(scope="module")
def front():
    scenario = load_scenario("front")
    planner = InformativeTreePlanner.for_scenario(scenario)
    belief = Belief.from_objects(scenario.objects)
    plan = planner.plan(scenario.robot.start_pose, belief, "m1", return_tree=True)
    return scenario, planner, belief, plan


def _reference_free_space(scenario, belief):
    """Free space built independently: the map plus every object disk at its mean, as circle obstacles."""
    disks = [CircleObstacle(f"disk_{o.name}", tuple(belief.marginal_mean(o.name)), o.radius) for o in scenario.objects]
    return scenario.workspace.free_space(scenario.robot.radius, disks)


def test_front_plan_is_feasible_and_collision_free(front):
    scenario, _, belief, plan = front
    assert plan.status is PlanStatus.SUCCESS and plan.succeeded
    assert plan.final_det <= scenario.planner.epsilon
    np.testing.assert_allclose(plan.waypoints[0], scenario.robot.start_pose[:2])
    free = _reference_free_space(scenario, belief)
    assert np.all(free.contains(plan.waypoints))
    w = plan.waypoints
    moving = np.any(w[1:] != w[:-1], axis=1)
    assert np.all(free.segments_free(w[:-1][moving], w[1:][moving]))
    steps = np.linalg.norm(np.diff(w, axis=0), axis=1)
    assert np.all(np.isclose(steps, scenario.planner.step) | np.isclose(steps, 0.0))


def test_every_tree_edge_is_collision_free(front):
    scenario, _, belief, plan = front
    tree = plan.tree
    assert tree is not None and tree.n_nodes == plan.nodes
    a, b = tree.edges()
    moving = np.any(a != b, axis=1)
    free = _reference_free_space(scenario, belief)
    assert np.all(free.segments_free(a[moving], b[moving]))
    child = np.flatnonzero(tree.parents >= 0)
    np.testing.assert_allclose(tree.costs[child], tree.costs[tree.parents[child]] + tree.dets[child], rtol=1e-12)


def test_offline_covariances_match_the_kalman_filter_replay(front):
    """Replaying the waypoints through Belief.update (measurements from the camera at p = μ) gives the
    same covariances: the planner's offline statistics are the filter's (separation principle)."""
    scenario, _, belief, plan = front
    camera = Camera.for_robot(scenario.robot)
    sight = SightChecker([o.geometry for o in scenario.workspace.obstacles])
    rng = np.random.default_rng(0)
    online = belief
    dets = [belief.marginal_det("m1")]
    for w in plan.waypoints:
        readings = camera.measure((w[0], w[1], 0.3), belief.mean, sight, rng)
        online = online.update(readings, camera, reference_means=belief.mean)
        dets.append(online.marginal_det("m1"))
    np.testing.assert_allclose(plan.dets, dets, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(plan.offline_covariances[-1], online.covariance, rtol=1e-9, atol=1e-15)
    assert plan.cost == pytest.approx(sum(dets[1:]), rel=1e-12)
    assert plan.log_det_cost == pytest.approx(float(np.sum(np.log(dets[1:]))), rel=1e-12)
    np.testing.assert_allclose(plan.offline_means, np.broadcast_to(belief.mean, plan.offline_means.shape))


def test_evaluate_path_joint_belief_matches_filter_and_batch():
    camera = Camera(3.0)
    cov = np.array([[0.3, 0.05, 0.1, 0.0], [0.05, 0.2, 0.0, 0.08], [0.1, 0.0, 0.25, 0.02], [0.0, 0.08, 0.02, 0.3]])
    belief = Belief(("a", "b"), [[2.0, 2.0], [5.0, 1.0]], cov)
    path = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.5], [3.5, 1.0], [3.5, 1.0]])
    score = evaluate_path(path, belief, "a", camera)
    rng = np.random.default_rng(1)
    online, dets = belief, [belief.marginal_det("a")]
    for w in path:
        online = online.update(camera.measure((w[0], w[1], 0.0), belief.mean, None, rng), camera, belief.mean)
        dets.append(online.marginal_det("a"))
    np.testing.assert_allclose(score.dets, dets, rtol=1e-9)
    assert score.cost == pytest.approx(path_cost(dets))
    batch = evaluate_paths(np.stack([path, path[::-1]]), belief, "a", camera)
    np.testing.assert_allclose(batch[0], dets, rtol=1e-9)
    assert batch[1, -1] == pytest.approx(batch[0, -1], rel=1e-9)  # information adds up in any order


def test_same_seed_same_plan_and_seed_recorded():
    scenario = load_scenario("front")
    params = dataclasses.replace(scenario.planner, max_iterations=400, escalation_rounds=0, prune_bound=False)
    planner = InformativeTreePlanner.for_scenario(scenario, params)
    belief = Belief.from_objects(scenario.objects)
    a = planner.plan(scenario.robot.start_pose, belief, "m1", seed=7)
    b = planner.plan(scenario.robot.start_pose, belief, "m1", seed=7)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert a.cost == b.cost and a.nodes == b.nodes and a.seed == 7
    assert a.stop_reason == "iterations" and a.iterations == 400


def test_anytime_history_improves_and_ends_at_the_plan_cost(front):
    *_, plan = front
    h = plan.history
    assert h.shape[0] >= 1
    assert np.all(np.diff(h[:, 2]) < 0)
    assert h[-1, 2] == pytest.approx(plan.cost, rel=1e-9)
    assert plan.time_to_first is not None and plan.time_to_first <= plan.time


def test_plan_is_a_read_only_value(front):
    *_, plan = front
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.cost = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        plan.waypoints[0, 0] = 1.0
    with pytest.raises(ValueError):
        plan.dets[0] = 1.0


def _room_world():
    """A closed room (walls on every side) around (7, 4); the robot starts outside it."""
    walls = (_box("s", 6, 3, 8, 3.2), _box("n", 6, 4.8, 8, 5), _box("w", 6, 3, 6.2, 5), _box("e", 7.8, 3, 8, 5))
    return Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), walls)


def test_invisible_object_is_provably_not_localisable():
    """The object sits in a closed room the robot is outside of: the lower bound is infinite, no search runs."""
    ws = _room_world()
    belief = Belief.from_priors(["m"], [[7.0, 4.0]], [np.eye(2) * 0.2])
    params = TreePlannerParams(max_iterations=10**7)
    planner = InformativeTreePlanner(ws, Camera(3.0), params, robot_radius=0.25, object_radii={"m": 0.2})
    plan = planner.plan((1.0, 1.0), belief, "m")
    assert plan.status is PlanStatus.NOT_LOCALISABLE and not plan.succeeded
    assert plan.status.provably_impossible and plan.iterations == 0
    assert plan.final_det == pytest.approx(belief.marginal_det("m"))
    assert math.isinf(plan.lower_bound)


def test_small_budget_is_not_reported_as_impossible():
    """One iteration without escalation finds nothing on front: 'none within the budget', not a proof."""
    scenario = load_scenario("front")
    params = dataclasses.replace(scenario.planner, max_iterations=1, escalation_rounds=0)
    plan = InformativeTreePlanner.for_scenario(scenario, params).plan(
        scenario.robot.start_pose, Belief.from_objects(scenario.objects), "m1")
    assert plan.status is PlanStatus.NO_INFORMATIVE_PATH and not plan.status.provably_impossible
    assert plan.stop_reason == "iterations" and math.isfinite(plan.lower_bound) and plan.lower_bound > 0


def test_unreachable_object_gives_no_path_when_the_search_is_exhausted():
    walls = (_box("s", 0.5, 0.5, 2.5, 0.7), _box("n", 0.5, 2.3, 2.5, 2.5), _box("w", 0.5, 0.5, 0.7, 2.5),
             _box("e", 2.3, 0.5, 2.5, 2.5))
    ws = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), walls)
    belief = Belief.from_priors(["m"], [[8.0, 6.0]], [np.eye(2) * 0.2])
    planner = InformativeTreePlanner(ws, Camera(3.0), TreePlannerParams(time_budget=5.0, max_iterations=10**7),
                                     robot_radius=0.25, object_radii={"m": 0.2})
    plan = planner.plan((1.5, 1.5), belief, "m")
    assert plan.status is PlanStatus.NOT_LOCALISABLE and plan.status.provably_impossible
    assert plan.stop_reason == "lower_bound_infinite" and plan.time < 5.0


def test_grasp_point_is_on_the_circle_free_and_nearest():
    ws = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), (_box("block", 3.0, 3.5, 4.6, 4.5),))
    free = ws.free_space(0.25)
    mu, contact, ref = np.array([5.0, 4.0]), 0.45, np.array([2.0, 4.0])
    x = grasp_point(mu, contact, ref, free)
    assert x is not None
    assert np.linalg.norm(x - mu) == pytest.approx(contact, abs=1e-9)
    assert free.contains(x[None])[0]
    angles = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    circle = mu + contact * np.column_stack([np.cos(angles), np.sin(angles)])
    best = np.min(np.linalg.norm(circle[free.contains(circle)] - ref, axis=1))
    assert np.linalg.norm(x - ref) <= best + contact * 2 * np.pi / 720
    # unobstructed: the radial projection exactly
    y = grasp_point(mu, contact, np.array([8.0, 4.0]), free)
    np.testing.assert_allclose(y, [5.45, 4.0])


def test_grasp_points_of_many_references_are_free_and_nearest_on_a_dense_circle():
    """The batch query (used for the biased inputs of new sets) against a 20000-point sampling of the circle."""
    ws = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), (_box("block", 3.0, 3.5, 4.6, 4.5),))
    free = ws.free_space(0.25)
    mu, contact = np.array([5.0, 4.0]), 0.45
    circle = GraspCircle(mu, contact, free)
    rng = np.random.default_rng(3)
    refs = np.vstack([rng.uniform([0.5, 0.5], [9.5, 7.5], (200, 2)), mu[None]])  # the centre itself too
    points, found = circle.nearest_each(refs)
    assert np.all(found)
    angles = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    dense = mu + contact * np.column_stack([np.cos(angles), np.sin(angles)])
    dense = dense[free.contains(dense)]
    np.testing.assert_allclose(np.linalg.norm(points - mu, axis=1), contact, atol=1e-9)
    assert np.all(free.contains(points))
    best = np.min(np.linalg.norm(dense[None, :, :] - refs[:, None, :], axis=2), axis=1)
    assert np.all(np.linalg.norm(points - refs, axis=1) <= best + contact * 2 * np.pi / 720)
    for ref, point in zip(refs[::20], points[::20], strict=True):
        np.testing.assert_array_equal(circle.nearest(ref), point)
    # no free point at all: nothing found
    walled = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), (_box("cover", 4.0, 3.0, 6.0, 5.0),))
    _, none = GraspCircle(mu, contact, walled.free_space(0.25)).nearest_each(refs[:5])
    assert not np.any(none)


def test_no_grasp_point_status_when_the_circle_is_blocked():
    # the object sits in a slot narrower than the robot: visible through the slot, never touchable
    ws = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)), (_box("l", 4.0, 3.0, 4.8, 5.0), _box("r", 5.2, 3.0, 6.0, 5.0),
                                                       _box("b", 4.8, 3.0, 5.2, 3.7)))
    belief = Belief.from_priors(["m"], [[5.0, 4.0]], [np.eye(2) * 0.05])
    planner = InformativeTreePlanner(ws, Camera(3.0), TreePlannerParams(time_budget=5.0),
                                     robot_radius=0.25, object_radii={"m": 0.15})
    plan = planner.plan((5.0, 6.5), belief, "m")
    assert plan.localised
    assert plan.status is PlanStatus.NO_GRASP_POINT and plan.grasp_point is None and not plan.succeeded


def test_objects_are_obstacles_for_the_waypoints():
    ws = Workspace(((0, 0), (10, 0), (10, 4), (0, 4)))
    belief = Belief.from_priors(["m", "big"], [[9.0, 2.0], [4.0, 2.0]], [np.eye(2) * 0.2, np.eye(2) * 0.01])
    radii = {"m": 0.2, "big": 1.0}
    planner = InformativeTreePlanner(ws, Camera(2.0), TreePlannerParams(max_iterations=3000), robot_radius=0.25,
                                     object_radii=radii)
    plan = planner.plan((1.0, 2.0), belief, "m", return_tree=True)
    assert plan.succeeded
    assert np.all(np.linalg.norm(plan.tree.positions - [4.0, 2.0], axis=1) >= 1.25 - 1e-9)
    a, b = plan.tree.edges()
    # segment-to-centre distance of every edge
    d = b - a
    t = np.clip(np.einsum("ij,ij->i", [4.0, 2.0] - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-12), 0, 1)
    assert np.all(np.linalg.norm(a + t[:, None] * d - [4.0, 2.0], axis=1) >= 1.25 - 1e-9)
    np.testing.assert_allclose(np.linalg.norm(plan.grasp_point - [9.0, 2.0]), 0.45)


def test_already_localised_object_gives_the_start_only():
    ws = Workspace(((0, 0), (10, 0), (10, 8), (0, 8)))
    belief = Belief.from_priors(["m"], [[3.0, 1.0]], [np.eye(2) * 1e-4])
    planner = InformativeTreePlanner(ws, Camera(3.0), robot_radius=0.25, object_radii={"m": 0.2})
    plan = planner.plan((1.0, 1.0), belief, "m")
    assert plan.succeeded and plan.horizon == 0 and plan.stop_reason in ("exhausted", "within_bound")
    assert plan.cost == pytest.approx(plan.dets[1])


def test_bad_calls_raise_our_errors():
    scenario = load_scenario("front")
    planner = InformativeTreePlanner.for_scenario(scenario)
    belief = Belief.from_objects(scenario.objects)
    with pytest.raises(PlanningError, match="free space"):
        planner.plan((5.0, 4.7), belief, "m1")  # inside the wall
    with pytest.raises(PlanningError, match="start"):
        planner.plan((np.nan, 1.0), belief, "m1")
    with pytest.raises(RipOptError, match="unknown object"):
        planner.plan((1.0, 1.0), belief, "nope")
    with pytest.raises(PlanningError, match="radius"):
        InformativeTreePlanner(scenario.workspace, Camera(3.0), robot_radius=0.25, object_radii={}).plan(
            (1.0, 1.0), belief, "m1")


def test_parameter_table_validation():
    with pytest.raises(ParameterError, match="p_v"):
        TreePlannerParams(p_v=1.0)
    with pytest.raises(ParameterError, match="unknown key"):
        from_table(TreePlannerParams, {"stepp": 0.5}, "planner")
    p = from_table(TreePlannerParams, {"inputs": [[0.5, 0.0], [0.0, 0.5]], "max_depth": 4}, "planner")
    assert p.inputs == ((0.5, 0.0), (0.0, 0.5)) and p.cell_size == 0.25


@pytest.mark.parametrize("status", list(PlanStatus))
def test_every_status_explains_itself(status: PlanStatus) -> None:
    text = status.explanation
    assert text and text[0].islower() and not text.endswith(".")  # reads inside a failure reason
    assert ("not a proof" in text) is (status is PlanStatus.NO_INFORMATIVE_PATH)
    assert ("certified" in text or "cannot" in text) is status.provably_impossible
