"""The refinement wrapper rip_opt.informative.refine (docs/concepts/informative-planning.md#refinement, issue 6).

References: an analytic optimum (one object, no obstacles: run straight at full step to the nearest
admissible spot and stay there), an independent covariance-form Kalman filter and shapely collision
checks of the accepted plans, and the tree planner's own plans as the baseline that must never lose.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from rip_opt.belief import Belief, Camera
from rip_opt.errors import ParameterError, PlanningError
from rip_opt.formulations.info_refine import InfoRefineSolverCache
from rip_opt.informative.evaluation import evaluate_path, log_det_cost
from rip_opt.informative.plan import InformativePlan, PlanStatus
from rip_opt.informative.planner import InformativeTreePlanner
from rip_opt.informative.refine import RefinementRecord, RefineOutcome, refine
from rip_opt.informative.refine_instances import PlanningInstance, random_instance
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams
from rip_opt.world.workspace import BUFFER_INFLATION, Workspace

ROBOT_R, OBJ_R = 0.25, 0.2


def kalman_dets(path: np.ndarray, instance: PlanningInstance) -> np.ndarray:
    """det Σ_i(k) for k = 0..F+1 by covariance-form Kalman updates with shapely line of sight."""
    mu = instance.belief.mean[0]
    sigma = instance.belief.marginal_cov(0)
    obstacles = [o.geometry for o in instance.workspace.obstacles]
    out = [float(np.linalg.det(sigma))]
    cam = instance.camera
    for w in path:
        d = float(np.linalg.norm(w - mu))
        seen = d <= cam.sensing_range and not any(g.intersects(shapely.LineString([w, mu])) for g in obstacles)
        if seen:
            r = (cam.sigma0 + cam.kappa * d) ** 2 * np.eye(2)
            gain = sigma @ np.linalg.inv(sigma + r)
            sigma = (np.eye(2) - gain) @ sigma @ (np.eye(2) - gain).T + gain @ r @ gain.T
        out.append(float(np.linalg.det(sigma)))
    return np.array(out)


def collision_free(path: np.ndarray, instance: PlanningInstance) -> bool:
    """Every disk along the path is inside the workspace and off the obstacles and the object's disk."""
    swept = shapely.LineString(path).buffer(instance.robot_radius) if len(path) > 1 else shapely.Point(
        path[0]).buffer(instance.robot_radius)
    if not instance.workspace.boundary_geometry.contains(swept):
        return False
    disk = shapely.Point(instance.belief.mean[0]).buffer(instance.object_radii["m1"])
    return not any(o.geometry.intersects(swept) for o in instance.workspace.obstacles) and not disk.intersects(swept)


def plan_from_path(path: np.ndarray, instance: PlanningInstance, epsilon: float) -> InformativePlan:
    score = evaluate_path(path, instance.belief, 0, instance.camera)
    return InformativePlan(
        object_id="m1", object_index=0, waypoints=path, grasp_point=None,
        offline_means=np.broadcast_to(instance.belief.mean, (path.shape[0] + 1, 1, 2)),
        offline_covariances=score.covariances, target_covariances=score.covariances, dets=score.dets,
        cost=score.cost, log_det_cost=float(log_det_cost(score.dets)), epsilon=epsilon, status=PlanStatus.SUCCESS)


def run_refine(plan: InformativePlan, instance: PlanningInstance, **kwargs: object) -> InformativePlan:
    return refine(plan, instance.workspace, instance.camera, instance.belief, robot_radius=instance.robot_radius,
                  object_radii=instance.object_radii, **kwargs)  # type: ignore[arg-type]


def open_field() -> PlanningInstance:
    workspace = Workspace(((0.0, 0.0), (20.0, 0.0), (20.0, 10.0), (0.0, 10.0)))
    belief = Belief.from_priors(["m1"], [[12.0, 5.0]], [[[0.3, 0.05], [0.05, 0.2]]])
    return PlanningInstance("open", workspace, Camera(30.0), belief, np.array([2.0, 5.0]), ROBOT_R, {"m1": OBJ_R}, "m1")


def test_refinement_converges_to_the_analytic_optimum_without_obstacles() -> None:
    """No obstacles, the object in range everywhere: each log det term only falls with the distance to μ,
    and after k steps of length ≤ δ that distance is ≥ max(D − kδ, R), so running straight at full step to
    the nearest admissible spot (distance R from μ) and staying there minimises every term at once."""
    instance = open_field()
    x0, mu = instance.start, instance.belief.mean[0]
    step, horizon = 0.5, 22
    # a tree-like path: zig-zag at first, then along the axis, ending 0.6 m short of μ
    xs = np.linspace(x0[0], mu[0] - 0.6, horizon + 1)
    ys = x0[1] + np.where(np.arange(horizon + 1) < 14, 0.1 * (-1.0) ** np.arange(horizon + 1), 0.0)
    ys[0] = x0[1]
    tree_path = np.column_stack([xs, ys])
    assert np.max(np.linalg.norm(np.diff(tree_path, axis=0), axis=1)) <= step
    epsilon = float(evaluate_path(tree_path, instance.belief, 0, instance.camera).dets[-1])
    params = RefineParams(step_max=step, cell_margin=2.0, tol=1e-9)
    out = run_refine(plan_from_path(tree_path, instance, epsilon), instance, params=params)
    record = RefinementRecord.of(out)
    assert record.outcome is RefineOutcome.ACCEPTED, record.reason

    nearest = ROBOT_R * BUFFER_INFLATION + OBJ_R + params.cell_clearance
    dist = np.maximum(np.linalg.norm(mu - x0) - step * np.arange(horizon + 1), nearest)
    analytic = mu + (x0 - mu) / np.linalg.norm(x0 - mu) * dist[:, None]
    dets = kalman_dets(analytic, instance)
    first = int(np.flatnonzero(dets[1:] <= epsilon)[0])  # trailing waypoints after ε are dropped
    assert out.horizon == first < horizon
    np.testing.assert_allclose(out.waypoints, analytic[:first + 1], atol=2e-3)
    analytic_full = float(np.sum(np.log(dets[1:])))
    assert record.candidate_log_det_cost_full == pytest.approx(analytic_full, abs=1e-3)
    assert out.cost == pytest.approx(float(np.sum(dets[1:first + 2])), rel=1e-6)
    assert out.source == "refined" and out.cost < record.tree_cost


@pytest.mark.slow
def test_never_worse_than_the_tree_over_seeded_instances() -> None:
    cache = InfoRefineSolverCache(max_entries=64)
    accepted = builds = solved = 0
    for seed in range(30):
        instance = random_instance(seed, horizon=4 + seed % 5, n_obstacles=3)
        planner = InformativeTreePlanner(instance.workspace, instance.camera,
                                         TreePlannerParams(max_iterations=300, seed=seed),
                                         robot_radius=instance.robot_radius, object_radii=instance.object_radii)
        tree = planner.plan(instance.start, instance.belief, "m1")
        out = run_refine(tree, instance, cache=cache)
        record = RefinementRecord.of(out)
        solved += record.stages > 0
        builds += record.stages > 0 and not record.solver_reused
        assert out.cost <= tree.cost + 1e-15
        if record.accepted:
            accepted += 1
            dets = kalman_dets(out.waypoints, instance)
            np.testing.assert_allclose(out.dets, dets, rtol=1e-8)
            assert dets[-1] <= tree.epsilon
            assert float(np.sum(dets[1:])) <= tree.cost
            assert collision_free(out.waypoints, instance)
            assert out.grasp_point is not None
            contact = float(np.linalg.norm(out.grasp_point - instance.belief.mean[0]))
            assert contact == pytest.approx(ROBOT_R + OBJ_R, abs=1e-9)
        else:
            np.testing.assert_array_equal(out.waypoints, tree.waypoints)
            assert out.source == "tree" and record.reason
    assert accepted >= 20
    assert builds == len(cache) < solved  # a solver is built once per shape, then reused


def test_forced_ipopt_failure_returns_the_tree_plan_with_the_reason() -> None:
    instance = random_instance(3, horizon=6)
    tree = InformativeTreePlanner(instance.workspace, instance.camera, TreePlannerParams(max_iterations=300),
                                  robot_radius=ROBOT_R, object_radii=instance.object_radii).plan(
        instance.start, instance.belief, "m1")
    out = run_refine(tree, instance, params=RefineParams(max_iter=1, tau_start=None))
    record = RefinementRecord.of(out)
    assert record.outcome is RefineOutcome.SOLVER_FAILED
    assert "Maximum_Iterations_Exceeded" in record.reason and record.ipopt_status == "Maximum_Iterations_Exceeded"
    assert out.source == "tree"
    np.testing.assert_array_equal(out.waypoints, tree.waypoints)
    assert out.cost == tree.cost and math.isnan(record.candidate_cost)


def test_disabled_failed_plans_and_bad_input() -> None:
    instance = open_field()
    path = np.array([[2.0, 5.0], [2.5, 5.0], [3.0, 5.0]])
    plan = plan_from_path(path, instance, 1.0)
    disabled = run_refine(plan, instance, params=RefineParams(enabled=False))
    assert RefinementRecord.of(disabled).outcome is RefineOutcome.DISABLED
    # no solve: a typed status, shown as "" in the old mapping and as the outcome in text
    from rip_opt.formulations.info_refine import IpoptStatus

    record = RefinementRecord.of(disabled)
    assert record.ipopt_status is IpoptStatus.NOT_SOLVED and not record.ipopt_converged
    assert disabled.refinement_info is not None and disabled.refinement_info["ipopt_status"] == ""
    assert record.status_text == "disabled"
    failed = run_refine(plan.__class__(**{**plan.__dict__, "status": PlanStatus.NO_INFORMATIVE_PATH}), instance)
    assert RefinementRecord.of(failed).outcome is RefineOutcome.NOT_APPLICABLE
    other = Belief.from_priors(["m1"], [[11.0, 5.0]], [np.eye(2) * 0.3])
    with pytest.raises(PlanningError, match="offline mean"):
        refine(plan, instance.workspace, instance.camera, other, robot_radius=ROBOT_R, object_radii={"m1": OBJ_R})
    with pytest.raises(ParameterError, match="linear_solver"):
        RefineParams(linear_solver="lapack")
    with pytest.raises(PlanningError, match="no refinement record"):
        RefinementRecord.of(plan)


def test_planner_refine_passes_the_planners_context_and_stores_the_typed_record() -> None:
    """``planner.refine(plan, belief)`` = ``refine`` with the planner's map, camera and radii spelled out;
    the plan carries the record object (enum statuses), the old mapping view stays plain strings."""
    from rip_opt.formulations.info_refine import IpoptStatus

    instance = random_instance(3, 10)
    planner = InformativeTreePlanner(instance.workspace, instance.camera, TreePlannerParams(max_iterations=300,
                                     seed=3), robot_radius=instance.robot_radius, object_radii=instance.object_radii)
    tree = planner.plan(instance.start, instance.belief, instance.object_id)
    assert tree.refinement is None and tree.refinement_info is None
    via_planner = planner.refine(tree, instance.belief)
    spelled_out = run_refine(tree, instance)
    record = via_planner.refinement
    assert isinstance(record, RefinementRecord) and RefinementRecord.of(via_planner) is record
    assert record.outcome is RefineOutcome.ACCEPTED and isinstance(record.ipopt_status, IpoptStatus)
    assert record.ipopt_converged and record.ipopt_status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert via_planner.cost == spelled_out.cost and np.array_equal(via_planner.waypoints, spelled_out.waypoints)
    # the exact cost of the returned path, recomputed by an independent Kalman filter
    assert math.isclose(via_planner.cost, float(np.sum(kalman_dets(via_planner.waypoints, instance)[1:])),
                        rel_tol=1e-9)
    info = via_planner.refinement_info
    assert info is not None and info["outcome"] == "accepted" and type(info["ipopt_status"]) is str
    assert info["ipopt_status"] == record.ipopt_status.value and str(record.ipopt_status) == info["ipopt_status"]


def test_refine_is_exported_lazily_and_the_tree_planner_stays_light() -> None:
    import subprocess
    import sys

    import rip_opt
    import rip_opt.informative as informative

    # the public name is the function even after the submodule of the same name was imported
    assert rip_opt.refine is refine and "refine" in dir(informative)
    # casadi loads only when an NLP is built, not on import nor on access to the public name
    code = "import sys, rip_opt.informative; assert 'casadi' not in sys.modules; f = rip_opt.informative.refine; " \
           "assert callable(f) and 'casadi' not in sys.modules"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        _ = informative.nothing  # type: ignore[attr-defined]


def test_the_record_carries_a_lower_bound_below_every_plan_it_compares() -> None:
    """Analytic case (open field, object in range everywhere): the straight run at full step is optimal
    among paths with moves <= step; the bound must not exceed its exact cost (Kalman filter), and the
    gaps J / LB of the tree and of the refined path are >= 1 (up to IPOPT's constraint tolerance)."""
    instance = open_field()
    x0, mu = instance.start, instance.belief.mean[0]
    step, horizon = 0.5, 22
    xs = np.linspace(x0[0], mu[0] - 0.6, horizon + 1)
    tree_path = np.column_stack([xs, np.full(horizon + 1, x0[1])])
    epsilon = float(evaluate_path(tree_path, instance.belief, 0, instance.camera).dets[-1])
    plan = plan_from_path(tree_path, instance, epsilon)
    assert plan.lower_bound == 0.0  # a hand-made plan carries no bound: refine computes one for its step
    out = run_refine(plan, instance, params=RefineParams(step_max=step, cell_margin=2.0))
    record = RefinementRecord.of(out)
    nearest = ROBOT_R * BUFFER_INFLATION + OBJ_R
    dist = np.maximum(np.linalg.norm(mu - x0) - step * np.arange(horizon + 1), nearest)
    analytic = mu + (x0 - mu) / np.linalg.norm(x0 - mu) * dist[:, None]
    dets = kalman_dets(analytic, instance)
    first = int(np.flatnonzero(dets[1:] <= epsilon)[0])
    optimum = float(np.sum(dets[1:first + 2]))
    assert 0 < record.lower_bound <= optimum * (1 + 1e-9) and record.bound_time > 0
    # tight here (open room): the refined path reaches the bound up to IPOPT's step tolerance
    assert record.certified_gap >= 1.0 - 1e-6 and record.tree_gap >= record.certified_gap
    assert out.lower_bound == record.lower_bound and out.certified_gap == pytest.approx(record.certified_gap)


def test_planner_bounds_are_reused_and_hold_for_refined_paths() -> None:
    """The tree's bound (moves <= the tree's step) is reused when the refinement's step is not longer,
    and is recomputed (never larger: more reach) for a longer step; every returned cost is above it."""
    cache = InfoRefineSolverCache(max_entries=64)
    for seed in range(6):
        instance = random_instance(seed, horizon=6, n_obstacles=3)
        planner = InformativeTreePlanner(instance.workspace, instance.camera,
                                         TreePlannerParams(max_iterations=300, seed=seed),
                                         robot_radius=instance.robot_radius, object_radii=instance.object_radii)
        tree = planner.plan(instance.start, instance.belief, "m1")
        if tree.status is not PlanStatus.SUCCESS:
            continue
        record = RefinementRecord.of(planner.refine(tree, instance.belief, cache=cache))
        assert record.lower_bound == tree.lower_bound > 0 and record.bound_time == 0.0
        # refined moves are <= step up to IPOPT's feasibility tolerance, hence the relative 1e-6
        assert record.lower_bound <= record.returned_cost * (1 + 1e-6) and record.lower_bound <= tree.cost
        longer = RefinementRecord.of(planner.refine(tree, instance.belief, cache=cache,
                                                    params=RefineParams(step_max=1.5 * planner.params.step)))
        assert 0 < longer.lower_bound <= tree.lower_bound
        assert longer.lower_bound <= longer.returned_cost * (1 + 1e-6)
