"""Planner soundness (issue 11): budget escalation, determinism, optimality with correlated priors."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativeTreePlanner, PlanStatus, evaluate_paths, path_cost
from rip_opt.informative.model import build_world
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import PolygonObstacle, Workspace, load_scenario


def _failure_small_range_planner(**changes: object) -> tuple[InformativeTreePlanner, Belief]:
    """The first planning call of ``failure_small_range`` (prior belief, the runner's 0.35 m disk)."""
    scenario = load_scenario("failure_small_range")
    params = dataclasses.replace(scenario.planner, **changes)
    planner = InformativeTreePlanner(scenario.workspace, Camera.for_robot(scenario.robot), params, robot_radius=0.35,
                                     object_radii={o.name: o.radius for o in scenario.objects})
    return planner, Belief.from_objects(scenario.objects)


@pytest.mark.parametrize("budget", [100, 500])
def test_escalation_finds_what_the_first_budget_misses(budget: int) -> None:
    """The mission's first call on failure_small_range (a 14-move minimum, certified): a first budget of
    ``budget`` iterations finds nothing — reported as "none within the budget", not as impossible — and the
    escalation (×4, at most twice) finds the plan; with the geodesic seeds (default) the plan is found
    too, within the same escalation cap."""
    seed = 1016164991
    planner, belief = _failure_small_range_planner(max_iterations=budget, escalation_rounds=0)
    first = planner.plan((1.0, 1.0, 0.0), belief, "m1", seed=seed)
    assert first.status is PlanStatus.NO_INFORMATIVE_PATH and first.iterations == budget
    assert not first.status.provably_impossible and first.min_horizon == 14
    planner, belief = _failure_small_range_planner(max_iterations=budget, geodesic_seeds=False)
    plan = planner.plan((1.0, 1.0, 0.0), belief, "m1", seed=seed)
    assert plan.succeeded and 1 <= plan.escalations <= 2
    assert budget < plan.iterations <= budget * 4 ** 2
    assert plan.cost >= plan.lower_bound
    planner, belief = _failure_small_range_planner(max_iterations=budget)
    seeded = planner.plan((1.0, 1.0, 0.0), belief, "m1", seed=seed)
    assert seeded.succeeded and seeded.escalations <= 2 and seeded.iterations <= budget * 4 ** 2
    assert seeded.lower_bound <= seeded.cost
    assert seeded.horizon >= seeded.min_horizon


def _fields(plan) -> dict:
    skip = {"time", "time_to_first", "bound_time", "history", "tree", "refinement_info"}
    return {f.name: getattr(plan, f.name) for f in dataclasses.fields(plan) if f.name not in skip}


@pytest.mark.parametrize("scenario_name", ["front", "failure_small_range"])
def test_same_seed_same_plan_field_by_field(scenario_name: str) -> None:
    """Default budgets are iteration counts: two runs of the same seed agree on every field but the clock."""
    scenario = load_scenario(scenario_name)
    planner = InformativeTreePlanner.for_scenario(scenario)
    assert planner.params.time_budget is None
    belief = Belief.from_objects(scenario.objects)
    a = planner.plan(scenario.robot.start_pose, belief, "m1", seed=11)
    b = planner.plan(scenario.robot.start_pose, belief, "m1", seed=11)
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for name in fa:
        va, vb = fa[name], fb[name]
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=name)
        elif isinstance(va, float) and math.isnan(va):
            assert math.isnan(vb), name
        else:
            assert va == vb, name
    np.testing.assert_array_equal(a.history[:, [0, 2]], b.history[:, [0, 2]])


MOVES = np.vstack([0.5 * np.column_stack([np.cos(a), np.sin(a)]) for a in [np.pi * np.arange(8) / 4]]
                  + [np.zeros((1, 2))])


def _correlated_instance(seed: int, horizon: int):
    """2–3 objects with a correlated prior, 0–2 walls; ε reachable within ``horizon`` moves; J* by brute force."""
    rng = np.random.default_rng([11, seed])
    while True:
        start = np.array([rng.uniform(0.5, 1.2), rng.uniform(0.5, 3.0)])
        walls = tuple(PolygonObstacle(f"w{k}", ((x - 0.08, y - h), (x + 0.08, y - h), (x + 0.08, y + h),
                                               (x - 0.08, y + h)))
                      for k, (x, y, h) in enumerate(zip(rng.uniform(1.7, 2.6, 2), rng.uniform(0.6, 2.9, 2),
                                                        rng.uniform(0.3, 0.8, 2), strict=True))
                      if k < seed % 3)
        ws = Workspace(((0.0, 0.0), (4.5, 0.0), (4.5, 3.5), (0.0, 3.5)), walls)
        n_obj = 2 + seed % 2
        means = np.column_stack([rng.uniform(2.6, 4.2, n_obj), rng.uniform(0.4, 3.1, n_obj)])
        a = rng.normal(size=(2 * n_obj, 2 * n_obj))
        cov = 0.03 * np.eye(2 * n_obj) + 0.1 * a @ a.T
        belief = Belief(tuple(f"m{j}" for j in range(n_obj)), means, 0.5 * (cov + cov.T))
        camera = Camera(float(rng.uniform(1.2, 2.2)), float(rng.uniform(0.02, 0.06)), float(rng.uniform(0.05, 0.15)))
        world = build_world(ws, (), 0.2, belief, dict.fromkeys(belief.names, 0.1), 0, False)
        free = world.tree_space
        if not free.contains(start[None])[0]:
            continue
        levels = []
        for length in range(horizon + 1):
            seqs = (np.array(list(itertools.product(range(9), repeat=length)), dtype=int) if length
                    else np.zeros((1, 0), dtype=int))
            paths = start + np.concatenate([np.zeros((seqs.shape[0], 1, 2)), np.cumsum(MOVES[seqs], axis=1)], axis=1)
            if length:
                p, q = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
                ok = np.ones(p.shape[0], dtype=bool)
                moving = np.any(p != q, axis=1)
                ok[moving] = free.segments_free(p[moving], q[moving])
                paths = paths[np.all(ok.reshape(seqs.shape[0], length), axis=1)]
            dets = evaluate_paths(paths, belief, 0, camera, world.sight)
            levels.append((dets[:, -1], np.asarray(path_cost(dets))))
        finals = [float(d.min()) for d, _ in levels]
        if not finals[horizon] < 0.5 * finals[horizon - 1] < 0.5 * finals[0]:
            continue
        eps = float(np.sqrt(finals[horizon] * finals[horizon - 1]))
        j_star = min(float(c[d <= eps].min()) for d, c in levels if np.any(d <= eps))
        return ws, start, belief, camera, eps, j_star


def test_default_tree_near_the_optimum_with_correlated_priors() -> None:
    """Brute force over U^{≤4} on 24 instances with 2–3 correlated objects: the default tree (same inputs, the
    horizon capped at 4; the geodesic seeds off, as their moves are not in U) is within 2 % of J* on ≥ 95 %
    of them, and never below J*."""
    ratios = []
    for seed in range(24):
        ws, start, belief, camera, eps, j_star = _correlated_instance(seed, 4)
        params = TreePlannerParams(n_headings=8, epsilon=eps, max_depth=4, objects_as_obstacles=False,
                                   geodesic_seeds=False)
        planner = InformativeTreePlanner(ws, camera, params, robot_radius=0.2,
                                         object_radii=dict.fromkeys(belief.names, 0.1))
        plan = planner.plan(start, belief, "m0", seed=seed)
        assert plan.succeeded, seed
        assert plan.cost >= j_star * (1 - 1e-9)
        ratios.append(plan.cost / j_star)
    ratios_arr = np.array(ratios)
    assert np.mean(ratios_arr <= 1.02) >= 0.95, ratios
