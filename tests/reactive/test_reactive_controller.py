"""Controller with the filter (forced solver failure brakes), barrier values against shapely, no NaN,
gripping Jacobian against finite differences, range scan against shapely rays, replanning checks."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, box

from rip_opt.belief import Belief
from rip_opt.formulations import cbf_qp
from rip_opt.formulations.cbf_qp import CbfQpResult, FilterStatus
from rip_opt.params.controller import ControllerParams
from rip_opt.reactive import (
    ReactiveController,
    SensedWorld,
    check_replanning,
    gripped_disk,
    gripping_inputs,
    gripping_jacobian,
    integrate_unicycle,
    simulate_range_scan,
)
from rip_opt.reactive.random_worlds import random_world

WS = box(0, 0, 10, 10)


def _controller(**kw):
    factory = kw.pop("filter_factory", None)
    return ReactiveController(WS, 0.2, 0.5, 1.5, 3.0, ControllerParams(**kw), filter_factory=factory)


def test_forced_solver_failure_brakes_the_robot():
    ctl = _controller(filter_factory=lambda spec: cbf_qp.CbfQpClarabel(spec, settings={"max_iter": 0}))
    sensed = SensedWorld(mapped_polygons=(box(4, 4, 5, 5),), convex_obstacles=(Point(2, 8).buffer(0.5),))
    step = ctl.step([1.0, 1.0, 0.3], sensed, [8.0, 8.0])
    assert np.linalg.norm(step.nominal) > 0.1
    assert step.braked and step.filter_status == "solver_failed"
    assert np.array_equal(step.command, np.zeros(2))


class _LyingFilter:
    """A safety filter that says "optimal" (or "optimal_inaccurate") and returns ``command``."""

    def __init__(self, command, status="optimal", slack=0.0):
        self.command, self.status, self.slack = np.asarray(command, float), status, slack

    def solve(self, u_nom, psi, h, grad_h):
        return CbfQpResult(status=self.status, u=self.command, slack=self.slack, active=False, solve_time=0.0,
                           solver="liar", barrier_values=np.asarray(h), cbf_margins=np.zeros(len(h)))


@pytest.mark.parametrize("status", ["optimal", "optimal_inaccurate"])
def test_solved_answer_ten_times_v_max_makes_the_controller_brake(status):
    """Issue: a "solved" answer of 10 v_max drove the robot out of the workspace.  It is refused."""
    ctl = _controller(filter_factory=lambda spec: _LyingFilter([10 * spec.v_max, 0.0], status))
    sensed = SensedWorld(mapped_polygons=(box(4, 4, 5, 5),))
    step = ctl.step([1.0, 1.0, 0.3], sensed, [8.0, 8.0])
    assert step.braked and step.filter_status == FilterStatus.REJECTED == "rejected"
    assert np.array_equal(step.command, np.zeros(2))


def test_answer_that_breaks_a_barrier_or_claims_a_huge_slack_is_refused():
    # Heading at the right wall, h = 0.1 so v <= alpha h = 0.2: v_max is within bounds but breaks the barrier.
    pose = [9.6, 5.0, 0.0]
    for liar in (_LyingFilter([0.5, 0.0]), _LyingFilter([0.5, 0.0], slack=1e3)):
        step = _controller(filter_factory=lambda spec, liar=liar: liar).step(pose, SensedWorld(), [9.9, 5.0],
                                                                             law="direct")
        assert step.filter_status == "rejected" and np.array_equal(step.command, np.zeros(2))


def test_an_own_filter_built_on_another_spec_is_still_checked_by_the_controller():
    """The controller skips its own check only for this package's filters built on its spec: a fast path
    built by a factory on a 100× larger barrier gain (a weaker barrier: v <= 100 alpha h) answers "optimal"
    (checked against its own rows), but the controller's rows (its gain) refuse the command."""
    import dataclasses

    def weak(spec):
        return cbf_qp.CbfQpFastPath(dataclasses.replace(spec, alpha=spec.alpha * 100))

    pose = [9.6, 5.0, 0.0]  # heading at the right wall, h = 0.1: v <= alpha h = 0.2 with the controller's gain
    step = _controller(filter_factory=weak).step(pose, SensedWorld(), [9.9, 5.0], law="direct")
    assert step.filter_status == "rejected" and np.array_equal(step.command, np.zeros(2))
    trusted = _controller().step(pose, SensedWorld(), [9.9, 5.0], law="direct")  # its own spec: applied
    assert trusted.filter_status == "optimal" and trusted.filter_active and 0.0 < trusted.command[0] <= 0.2 + 1e-6


def test_lying_solvers_never_drive_the_robot_out_of_the_workspace(monkeypatch):
    """Both solvers of the default filter claim success with 10 v_max at every call: the robot, driven at
    the wall close enough for the barrier to bind (so the solvers are asked), brakes at every step and
    stays where it was (inside the workspace) instead of leaving it."""

    def lying_daqp(H, f, A, bupper, blower, sense, **settings):
        x = np.zeros(H.shape[0])
        x[0] = 5.0
        return x, 0.0, 1, {"iterations": 1, "nodes": 1, "lam": np.zeros(len(bupper))}

    class LyingClarabel:
        def __init__(self, *args, **kwargs):
            pass

        def solve(self):
            import clarabel

            class Solution:
                status = clarabel.SolverStatus.Solved
                x = (5.0, 0.0, 0.0)
                iterations = 1

            return Solution()

    import clarabel

    monkeypatch.setattr(cbf_qp.daqp, "solve", lying_daqp)
    monkeypatch.setattr(clarabel, "DefaultSolver", LyingClarabel)
    ctl = _controller()
    pose = np.array([9.6, 5.0, 0.0])
    for _ in range(50):
        step = ctl.step(pose, SensedWorld(), [20.0, 5.0], law="direct")
        assert step.braked and step.filter_status == "rejected"
        pose = integrate_unicycle(pose, step.command, 0.05)
    assert WS.contains(Point(pose[:2])) and np.allclose(pose, [9.6, 5.0, 0.0])


def test_filter_passes_a_safe_nominal_and_barriers_match_shapely():
    ctl = _controller()
    obstacles = (box(4, 4, 5, 5), Point(2, 8).buffer(0.5, quad_segs=16))
    sensed = SensedWorld(mapped_polygons=obstacles[:1], convex_obstacles=obstacles[1:],
                         movable_centers=np.array([[7.0, 2.0]]), movable_radii=np.array([0.3]))
    pose = np.array([3.0, 6.0, 0.4])
    step = ctl.step(pose, sensed, [8.0, 8.0])
    assert step.filter_status == "optimal" and not step.filter_active
    assert np.allclose(step.command, step.nominal, atol=1e-6)
    p = pose[:2] + ctl.params.lookahead * np.array([np.cos(pose[2]), np.sin(pose[2])])
    radius = 0.2 + max(ctl.params.margin, ctl.params.lookahead)
    ref = [WS.exterior.distance(Point(p)) - radius]
    ref += [g.distance(Point(p)) - radius for g in obstacles]
    ref += [np.linalg.norm(p - [7.0, 2.0]) - 0.3 - radius]
    assert np.allclose(np.sort(step.barrier_values), np.sort(ref), atol=1e-9)


def test_closed_loop_passes_an_unknown_obstacle_on_the_straight_line_to_the_goal():
    ctl = _controller(alpha=5.0)
    wall = Point(3.0, 1.0).buffer(0.4, quad_segs=16)
    sensed = SensedWorld(convex_obstacles=(wall,))
    pose = np.array([1.0, 1.0, 0.0])
    worst = np.inf
    for _ in range(200):
        step = ctl.step(pose, sensed, [9.0, 1.0])
        pose = integrate_unicycle(pose, step.command, 0.05)
        worst = min(worst, wall.distance(Point(pose[:2])) - 0.2)
    assert worst >= 0.0


def test_commands_are_finite_and_bounded_everywhere():
    w = random_world(3)
    ctl = ReactiveController(w.workspace, w.robot_radius, 0.5, 1.5, 3.0)
    sensed = SensedWorld(mapped_polygons=w.familiar, convex_obstacles=w.convex)
    rng = np.random.default_rng(0)
    blocked = shapely.unary_union(w.obstacles).buffer(0.2)
    n = 0
    while n < 150:
        q = rng.uniform(0.3, 9.7, 2)
        if blocked.contains(Point(q)):
            continue
        n += 1
        for target in (w.goal, q):  # including "already at the target"
            step = ctl.step([*q, rng.uniform(-np.pi, np.pi)], sensed, target)
            assert np.all(np.isfinite(step.command)) and np.all(np.isfinite(step.nominal))
            assert abs(step.command[0]) <= 0.5 + 1e-9 and abs(step.command[1]) <= 1.5 + 1e-9


def test_waypoints_are_followed_in_order_and_arrival_is_reported():
    ctl = _controller()
    waypoints = np.array([[3.0, 3.0], [6.0, 3.0], [6.0, 6.0]])
    pose = np.array([1.0, 1.0, 0.0])
    visited: list[int] = []
    for _ in range(1200):
        step = ctl.step(pose, SensedWorld(), waypoints)
        if not visited or visited[-1] != step.waypoint_index:
            visited.append(step.waypoint_index)
        if step.arrived:
            break
        pose = integrate_unicycle(pose, step.command, 0.05)
    assert step.arrived and visited == [0, 1, 2]
    assert ctl.arrived(pose, waypoints[-1])
    assert np.linalg.norm(pose[:2] - waypoints[-1]) <= ctl.params.arrive_tolerance


@pytest.mark.parametrize("psi", [0.0, 0.7, -2.5])
def test_gripped_disk_velocity_is_T_times_inputs(psi):
    rho, r = 0.15, 0.2
    pose = np.array([2.0, 3.0, psi])
    for u in ([0.3, 0.0], [0.0, 1.0], [0.2, -0.8]):
        dt = 1e-6
        ahead = gripped_disk(integrate_unicycle(pose, u, dt), r, rho)[0]
        behind = gripped_disk(integrate_unicycle(pose, u, -dt), r, rho)[0]
        fd = (ahead - behind) / (2 * dt)
        assert np.allclose(fd, gripping_jacobian(psi, rho) @ u, atol=1e-7)
        assert np.allclose(gripping_inputs(gripping_jacobian(psi, rho) @ u, psi, rho), u)
    assert gripped_disk(pose, r, rho)[1] == pytest.approx(rho + r)


def test_holding_an_object_the_gripped_disk_reaches_its_target_safely():
    ctl = _controller()
    obstacle = box(4.5, 4.0, 5.5, 6.0)
    sensed = SensedWorld(mapped_polygons=(obstacle,))
    pose = np.array([2.0, 5.0, 0.0])
    rho = 0.15
    target = np.array([8.0, 5.2])
    worst = np.inf
    for _ in range(1500):
        step = ctl.step(pose, sensed, target, holding=rho)
        if step.arrived:
            break
        pose = integrate_unicycle(pose, step.command, 0.05)
        c, rad = gripped_disk(pose, 0.2, rho)
        worst = min(worst, obstacle.distance(Point(c)) - rad)
    assert step.arrived and worst >= 0.0


def test_range_scan_matches_shapely_rays():
    rng = np.random.default_rng(4)
    geoms = [Point(3, 3).buffer(0.7), box(5, 1, 6, 4), Point(2, 6).buffer(0.5)]
    union = shapely.unary_union(geoms)
    pose = np.array([3.5, 4.5, 0.3])
    scan = simulate_range_scan(pose, geoms, 64, 4.0)
    for ang, rng_k in zip(scan.angles, scan.ranges, strict=True):
        far = pose[:2] + 4.0 * np.array([np.cos(ang), np.sin(ang)])
        hit = LineString([pose[:2], far]).intersection(union)
        ref = 4.0 if hit.is_empty else Point(pose[:2]).distance(hit)
        assert rng_k == pytest.approx(ref, abs=1e-9)
    assert set(scan.hit_geometries) <= {0, 1, 2}
    assert rng is not None


def test_replanning_conditions():
    belief = Belief.from_priors(["m1"], [[5.0, 5.0]], [np.eye(2) * 0.1])
    det = belief.marginal_det("m1")
    prm = ControllerParams()
    ok = check_replanning(1, belief, [5.0, 5.0], det, [1.0, 1.0], [box(3, 3, 4, 4)], 0.2, prm, obj="m1")
    assert ok.condition is None
    unc = check_replanning(1, belief, [5.0, 5.0], det - 2 * prm.eps_sigma, None, [], 0.2, prm, obj="m1")
    assert unc.condition == "uncertainty"
    shift = check_replanning(1, belief, [5.0, 5.4], det, None, [], 0.2, prm, obj="m1")
    assert shift.condition == "mean_shift" and shift.detail["mean_shift"] == pytest.approx(0.4)
    bad = check_replanning(1, belief, [5.0, 5.0], det, [3.5, 3.5], [box(3, 3, 4, 4)], 0.2, prm, obj="m1")
    assert bad.condition == "invalid_waypoint"
    near = check_replanning(1, belief, [5.0, 5.0], det, [4.1, 3.5], [box(3, 3, 4, 4)], 0.2, prm, obj="m1")
    assert near.condition == "invalid_waypoint"  # within the robot radius of the obstacle


def _door_world():
    """A 6 × 4 m room split by a wall at x = 3 with a 0.8 m door (y in 1.6 … 2.4)."""
    walls = (box(2.9, 0.0, 3.1, 1.6), box(2.9, 2.4, 3.1, 4.0))
    return box(0.0, 0.0, 6.0, 4.0), walls


def _carry_through_door(carry_barriers: bool, steps: int = 900):
    ws, walls = _door_world()
    robot_r, rho = 0.25, 0.2
    ctl = ReactiveController(ws, robot_r, 0.5, 1.5, 3.0, ControllerParams(carry_barriers=carry_barriers))
    sensed = SensedWorld(mapped_polygons=walls)
    pose = np.array([1.0, 2.05, 0.05])
    target = np.array([5.0, 2.0])
    union = shapely.unary_union(walls)
    worst_robot = worst_object = np.inf
    arrived = False
    for _ in range(steps):
        step = ctl.step(pose, sensed, target, holding=rho, law="direct")
        if step.arrived:
            arrived = True
            break
        pose = integrate_unicycle(pose, step.command, 0.05)
        obj = pose[:2] + (robot_r + rho) * np.array([np.cos(pose[2]), np.sin(pose[2])])
        for centre, radius, name in ((pose[:2], robot_r, "robot"), (obj, rho, "object")):
            clearance = min(union.distance(Point(centre)), ws.exterior.distance(Point(centre))) - radius
            if name == "robot":
                worst_robot = min(worst_robot, clearance)
            else:
                worst_object = min(worst_object, clearance)
    return arrived, pose, worst_robot, worst_object


def test_carry_barriers_take_the_pair_through_a_door_the_circumscribed_disk_does_not_fit():
    """Robot r = 0.25 m with an object ρ = 0.2 m: the circumscribed disk (0.45 m + margin) needs a
    0.94 m gap, the pair driving straight only 2 (r + max(margin, d)) = 0.6 m.  With its own barriers
    the pair passes the 0.8 m door, both disks clear of the walls (shapely) all the way."""
    arrived, pose, worst_robot, worst_object = _carry_through_door(True)
    assert arrived and pose[0] > 3.5
    assert worst_robot >= 0.0 and worst_object >= 0.0
    blocked, pose_disk, worst_disk_robot, _ = _carry_through_door(False, steps=400)
    assert not blocked and pose_disk[0] < 3.0  # the paper's disk model stops before the door
    assert worst_disk_robot >= 0.0


def test_condition_test_agrees_with_the_singular_values():
    """The adaptive heading law's test ``σ₁ ≤ L σ₂`` without an SVD, against numpy's singular values on
    seeded random 2 × 2 matrices (ties within 1e-9 skipped), plus the zero and a singular matrix."""
    from rip_opt.reactive.controller import condition_at_most

    rng = np.random.default_rng(11)
    compared = 0
    for _ in range(3000):
        m = rng.normal(size=(2, 2)) * rng.uniform(1e-3, 1e3)
        limit = float(rng.uniform(1.0, 30.0))
        sv = np.linalg.svd(m, compute_uv=False)
        if abs(sv[0] / sv[-1] - limit) <= 1e-9 * limit:
            continue
        assert condition_at_most(m, limit) == bool(sv[0] <= limit * sv[-1])
        compared += 1
    assert compared > 2900
    assert condition_at_most(np.zeros((2, 2)), 10.0) and not condition_at_most(np.array([[1.0, 0.0], [0.0, 0.0]]), 10.0)
    assert condition_at_most(np.diag([3.0, 1.0]), 3.0 + 1e-12) and not condition_at_most(np.diag([3.0, 1.0]), 2.999)


def test_control_step_is_a_complete_frozen_dataclass():
    import dataclasses

    from rip_opt.reactive.controller import ControlStep

    step = _controller().step([1.0, 1.0, 0.3], SensedWorld(mapped_polygons=(box(4, 4, 5, 5),)), [8.0, 8.0])
    assert set(vars(step)) == {f.name for f in dataclasses.fields(ControlStep)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        step.arrived = True  # type: ignore[misc]
    assert step == dataclasses.replace(step)
