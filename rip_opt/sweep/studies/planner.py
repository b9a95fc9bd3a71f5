"""Informative tree planner (issue 4): ``rip-opt bench planner``, benchmarks/bench_planner.py.

Trial kinds and config groups, all measured in one run:

- ``planner`` on ``front`` (object ``m1``): ``front/stop_at_first`` times the first feasible plan
  (target ≤ 0.2 s median plan call); ``front/iterations=N`` runs ``N`` iterations and records the
  best cost at the checkpoints 50, 100, 200, … ≤ N from the plan's history (the anytime curve) and
  the expansion rates (target ≥ 2e4 expansions/s).
- ``planner_gap``: cost of the tree against the brute-force optimum over ``U^{≤F}`` on small random
  instances (5 m × 4 m, 1–3 boxes, 1–2 objects, |U| = 9: eight headings and "stay"; ε set so that a
  solution needs ≥ F − 1 moves), for a small and a generous iteration budget.
- ``planner_scaling``: time to first feasible and expansion rates for 1, 5, 10 objects × 5, 20, 50
  random convex obstacles in a 20 m × 20 m workspace.
- ``planner_hard``: the default planner, then the refinement, on the seeded hard instances of
  :mod:`rip_opt.informative.hard_instances` (24; quick 4); the certified gap ``J / LB`` of both, median,
  worst and the count above 1.05 (target ≤ 1.05 on every instance), the time of the lower bound the plan
  carries (target ≤ 0.1 s median; worst too; it includes the chord-reach tightening where the planner
  ran it, the plain bound left a gap above ``escalate_gap``) and the plan time (median, worst).

Rates are per second of the whole plan call (set-up and exact re-score included): ``expansions``
counts the attempted extensions (node × input pairs, collision-rejected ones included),
``created`` the child nodes actually added to the tree (``nodes − 1``).  Every row has
``plan_status``, ``cost`` and the plan time ``wall_plan_s``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rip_opt.sweep.report import as_float, markdown_table
from rip_opt.sweep.studies._base import (
    Row,
    Study,
    StudyOption,
    StudyPlan,
    StudyReport,
    StudySettings,
    median,
    ok_rows,
    take,
    verdict,
)
from rip_opt.sweep.trial import Measured, TrialConfig

CHECKPOINTS = (50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000)
TARGET_FIRST_S = 0.2
TARGET_RATE = 2e4


def _timings(plan: Any) -> dict[str, float]:
    return {"plan_s": float(plan.time),
            "first_feasible_s": math.nan if plan.time_to_first is None else float(plan.time_to_first),
            "expansions_per_s": plan.expansions / plan.time, "created_per_s": (plan.nodes - 1) / plan.time}


def planner_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Plan for one object of a built-in scenario with the ``planner`` overrides; the anytime checkpoints."""
    from rip_opt.belief import Belief
    from rip_opt.informative import InformativeTreePlanner
    from rip_opt.sim.mission import apply_overrides
    from rip_opt.world import load_scenario

    p = take(params, {"scenario", "object", "planner", "checkpoints"}, "planner")
    scenario = load_scenario(str(p.get("scenario", "front")))
    if p.get("planner"):
        scenario = apply_overrides(scenario, {"planner": p["planner"]})
    obj = str(p.get("object", scenario.objects[0].name))
    plan = InformativeTreePlanner.for_scenario(scenario).plan(
        scenario.robot.start_pose, Belief.from_scenario(scenario), obj, seed=seed)
    values: dict[str, Any] = {"scenario": scenario.name, "object": obj, "plan_status": plan.status.value,
                              "cost": float(plan.cost), "log_det_cost": float(plan.log_det_cost),
                              "horizon": int(plan.horizon), "iterations": int(plan.iterations),
                              "nodes": int(plan.nodes), "stop_reason": plan.stop_reason}
    history = plan.history
    for c in p.get("checkpoints", ()):
        reached = history[history[:, 0] <= c]
        values[f"cost_at_{c}"] = float(reached[-1, 2]) if reached.shape[0] else math.inf
    return Measured(values=values, timings=_timings(plan))


def _box(name: str, c: np.ndarray, w: float, h: float) -> Any:
    from rip_opt.world import PolygonObstacle

    x, y = float(c[0]), float(c[1])
    return PolygonObstacle(name, ((x - w, y - h), (x + w, y - h), (x + w, y + h), (x - w, y + h)))


def small_instance(rng: np.random.Generator, horizon: int) -> tuple[Any, np.ndarray, Any, Any, float, float]:
    """A 5 m × 4 m world, 1–3 boxes, 1–2 objects; ε set so that a solution needs ≥ F−1 moves; J* by brute force.

    Returns ``(workspace, start, belief, camera, ε, J*)`` where ``J*`` is the least cost over every
    collision-free input sequence of length ≤ ``horizon`` whose final ``det Σ_0 ≤ ε``.
    """
    from rip_opt.belief import Belief, Camera
    from rip_opt.informative import evaluate_paths, path_cost
    from rip_opt.world import SightChecker, Workspace

    moves = np.vstack([0.5 * np.column_stack([np.cos(a), np.sin(a)]) for a in [np.pi * np.arange(8) / 4]]
                      + [np.zeros((1, 2))])
    while True:
        start = np.array([rng.uniform(0.6, 1.4), rng.uniform(0.6, 3.4)])
        obstacles = tuple(_box(f"o{k}", rng.uniform([1.5, 0.3], [4.0, 3.7]), rng.uniform(0.1, 0.4),
                               rng.uniform(0.1, 0.6)) for k in range(int(rng.integers(1, 4))))
        ws = Workspace(((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)), obstacles)
        free = ws.free_space(0.2)
        if not free.contains(start[None])[0]:
            continue
        n_obj = int(rng.integers(1, 3))
        means = np.column_stack([rng.uniform(2.5, 4.7, n_obj), rng.uniform(0.3, 3.7, n_obj)])
        belief = Belief.from_priors([f"m{j}" for j in range(n_obj)], means,
                                    [0.05 * np.eye(2) + 0.1 * (a @ a.T) for a in rng.normal(size=(n_obj, 2, 2))])
        camera = Camera(float(rng.uniform(1.2, 2.0)), 0.02, 0.1)
        sight = SightChecker([o.geometry for o in obstacles])
        best_final = []
        levels = []
        for length in range(horizon + 1):
            seqs = (np.array(list(itertools.product(range(moves.shape[0]), repeat=length)), dtype=int)
                    if length else np.zeros((1, 0), dtype=int))
            paths = start + np.concatenate([np.zeros((seqs.shape[0], 1, 2)), np.cumsum(moves[seqs], axis=1)], axis=1)
            ok = np.ones(seqs.shape[0], dtype=bool)
            if length:
                a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
                moving = np.any(a != b, axis=1)
                edge_ok = np.ones(a.shape[0], dtype=bool)
                keys, inverse = np.unique(np.round(np.hstack([a[moving], b[moving]]), 9), axis=0, return_inverse=True)
                edge_ok[moving] = free.segments_free(keys[:, :2], keys[:, 2:])[inverse.reshape(-1)]
                ok = np.all(edge_ok.reshape(seqs.shape[0], length), axis=1)
            dets = evaluate_paths(paths[ok], belief, 0, camera, sight)
            levels.append((dets[:, -1], np.asarray(path_cost(dets))))
            best_final.append(float(dets[:, -1].min()))
        lo, hi = best_final[horizon - 1], best_final[horizon - 2]
        if not hi > 1.5 * lo or hi >= 0.5 * best_final[0]:
            continue
        eps = float(np.sqrt(lo * hi))
        best_cost = [float(c[d <= eps].min()) for d, c in levels if np.any(d <= eps)]
        return ws, start, belief, camera, eps, min(best_cost)


def gap_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """The tree's cost over the brute-force optimum on the small instance of ``seed`` (module docstring)."""
    from rip_opt.informative import InformativeTreePlanner
    from rip_opt.params.planner import TreePlannerParams

    p = take(params, {"horizon", "iterations"}, "planner_gap")
    horizon = int(p.get("horizon", 4))
    ws, start, belief, camera, eps, j_star = small_instance(np.random.default_rng([4, seed]), horizon)
    tree_params = TreePlannerParams(n_headings=8, step=0.5, epsilon=eps, max_depth=horizon,
                                    max_iterations=int(p["iterations"]), time_budget=30.0,
                                    objects_as_obstacles=False, seed=seed)
    planner = InformativeTreePlanner(ws, camera, tree_params, robot_radius=0.2,
                                     object_radii={n: 0.1 for n in belief.names})
    plan = planner.plan(start, belief, "m0")
    ratio = plan.cost / j_star if plan.localised else math.inf
    return Measured(values={"plan_status": plan.status.value, "cost": float(plan.cost), "optimum": j_star,
                            "epsilon": eps, "cost_ratio": ratio}, timings=_timings(plan))


def _random_polygons(rng: np.random.Generator, count: int, start: np.ndarray) -> list[Any]:
    from shapely.geometry import MultiPoint

    from rip_opt.world import PolygonObstacle

    out: list[Any] = []
    while len(out) < count:
        c = rng.uniform(1.0, 19.0, 2)
        if np.linalg.norm(c - start) < 2.0:
            continue
        angles = np.sort(rng.uniform(0, 2 * np.pi, 6))
        pts = c + np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(0.2, 0.8, (6, 1))
        hull = tuple((float(x), float(y)) for x, y in MultiPoint(pts).convex_hull.exterior.coords)[:-1]
        out.append(PolygonObstacle(f"p{len(out)}", hull))
    return out


def scaling_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One random 20 m × 20 m world with ``objects`` objects and ``obstacles`` obstacles (module docstring)."""
    from rip_opt.belief import Belief, Camera
    from rip_opt.informative import InformativeTreePlanner
    from rip_opt.params.planner import TreePlannerParams
    from rip_opt.world import Workspace

    p = take(params, {"objects", "obstacles", "iterations"}, "planner_scaling")
    n_obj, n_obs = int(p["objects"]), int(p["obstacles"])
    start = np.array([1.0, 1.0])
    rng = np.random.default_rng(100 * n_obj + n_obs + 7919 * seed)
    ws = Workspace(((0, 0), (20, 0), (20, 20), (0, 20)), tuple(_random_polygons(rng, n_obs, start)))
    free = ws.free_space(0.25)
    means: list[np.ndarray] = []
    while len(means) < n_obj:
        m = rng.uniform(2.0, 19.0, 2)
        if free.contains(m[None])[0] and np.linalg.norm(m - start) > 6.0:
            means.append(m)
    belief = Belief.from_priors([f"m{j}" for j in range(n_obj)], means, [0.3 * np.eye(2)] * n_obj)
    tree_params = TreePlannerParams(max_iterations=int(p["iterations"]), time_budget=30.0, seed=seed,
                                    objects_as_obstacles=False)
    planner = InformativeTreePlanner(ws, Camera(3.0), tree_params, robot_radius=0.25,
                                     object_radii={n: 0.2 for n in belief.names})
    plan = planner.plan(start, belief, "m0")
    return Measured(values={"objects": n_obj, "obstacles": n_obs, "plan_status": plan.status.value,
                            "cost": float(plan.cost)}, timings=_timings(plan))


def hard_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """The default plan and its certificate on hard instance ``seed`` (module docstring)."""
    from rip_opt.informative.hard_instances import default_run

    p = take(params, {"refine"}, "planner_hard")
    values = default_run(seed, refine=bool(p.get("refine", True)))
    timings = {k: float(values.pop(k)) for k in ("plan_s", "bound_s", "refine_s")}
    values.setdefault("cost", values["tree_cost"])  # every planner-study row has plan_status, cost, wall_plan_s
    return Measured(values=values, timings=timings)


def plan(settings: StudySettings) -> StudyPlan:
    """``front`` first-feasible and anytime runs, brute-force gaps, scaling (module docstring)."""
    quick = settings.quick
    iterations = int(settings.option("iterations", 1000 if quick else 20000))
    checkpoints = [c for c in CHECKPOINTS if c <= iterations]
    front = [TrialConfig.of("planner", "front/stop_at_first", scenario="front",
                            planner={"stop_at_first": True, "time_budget": 5.0}),
             TrialConfig.of("planner", f"front/iterations={iterations}", scenario="front",
                            planner={"max_iterations": iterations, "time_budget": 60.0}, checkpoints=checkpoints)]
    horizon = 4 if quick else 5
    gap = [TrialConfig.of("planner_gap", f"gap/F{horizon}/iterations={b}", horizon=horizon, iterations=b)
           for b in ((100, 2000) if quick else (300, 20000))]
    scaling = [TrialConfig.of("planner_scaling", f"scaling/objects={k},obstacles={n}", objects=k, obstacles=n,
                              iterations=200 if quick else 2000)
               for k, n in itertools.product((1, 5, 10), (5, 20, 50))]
    hard = [TrialConfig.of("planner_hard", "hard/default", refine=True)]
    return (StudyPlan.product(front, settings.seed_range(3, 21), "Front: object m1.")
            + StudyPlan.product(hard, settings.seed_range(4, 24), "Hard: one seeded hard instance per seed.")
            + StudyPlan.product(gap, settings.seed_range(2, 20), "Gap: one small random instance per seed.")
            + StudyPlan.product(scaling, settings.seed_range(1, 5), "Scaling: one random world per seed."))


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """First feasible, anytime curve and rates on front; gap to the optimum; scaling."""
    ok = ok_rows(rows)
    first = [r for r in ok if r["config_id"] == "front/stop_at_first"]
    anytime = [r for r in ok if r["config_id"].startswith("front/iterations=")]
    first_median = median(as_float(r["wall_plan_s"]) for r in first)
    columns = [c for c in (f"cost_at_{c}" for c in CHECKPOINTS) if anytime and c in anytime[0]]
    curve = [[int(c.removeprefix("cost_at_")), median(as_float(r[c]) for r in anytime)] for c in columns]
    rates = [median(as_float(r["wall_expansions_per_s"]) for r in anytime),
             median(as_float(r["wall_created_per_s"]) for r in anytime)]
    gaps: dict[str, list[float]] = {}
    for r in ok:
        if r["kind"] == "planner_gap":
            gaps.setdefault(r["config_id"].rsplit("=", 1)[1], []).append(as_float(r["cost_ratio"]))
    scaling = []
    for cid in dict.fromkeys(r["config_id"] for r in ok if r["kind"] == "planner_scaling"):
        mine = [r for r in ok if r["config_id"] == cid]
        scaling.append([mine[0]["objects"], mine[0]["obstacles"],
                        median(as_float(r["wall_first_feasible_s"]) for r in mine),
                        median(as_float(r["wall_expansions_per_s"]) for r in mine),
                        median(as_float(r["wall_created_per_s"]) for r in mine)])
    hard = [r for r in ok if r["kind"] == "planner_hard"]
    tree_gaps = [as_float(r["tree_gap"]) for r in hard]
    final_gaps = [as_float(r["final_gap"]) for r in hard]
    bound_times = [as_float(r["wall_bound_s"]) for r in hard]
    plan_times = [as_float(r["wall_plan_s"]) for r in hard]
    gap_cells = [f"{g:.4f}" for g in (median(tree_gaps), max(tree_gaps, default=math.nan), median(final_gaps),
                                      max(final_gaps, default=math.nan))]
    hard_row = [len(hard), *gap_cells, sum(g > 1.05 for g in final_gaps), median(bound_times),
                max(bound_times, default=math.nan), median(plan_times), max(plan_times, default=math.nan)]
    met = None
    if first and anytime:
        met = first_median <= TARGET_FIRST_S and rates[0] >= TARGET_RATE
    blocks = (
        f"## First feasible plan on `front` (target ≤ {TARGET_FIRST_S} s median: "
        f"{verdict(first_median <= TARGET_FIRST_S)})",
        markdown_table(["median plan call with stop_at_first [s]", "n"], [[first_median, len(first)]]),
        "## Anytime curve on `front` (median best cost over seeds)",
        markdown_table(["iterations", "best cost J"], curve),
        f"## Expansion rate on `front` (median over the anytime runs; target ≥ {TARGET_RATE:g}/s: "
        f"{verdict(rates[0] >= TARGET_RATE)})",
        markdown_table(["median expansions/s", "median created nodes/s"], [rates]),
        "## Gap to the brute-force optimum (cost / J*)",
        markdown_table(["iterations", "n", "median", "max", "share ≤ 1.05"],
                       [[b, len(r), float(np.median(r)), float(np.max(r)), float(np.mean(np.asarray(r) <= 1.05))]
                        for b, r in gaps.items()]),
        f"## Scaling (20 m × 20 m, random obstacles; target ≥ {TARGET_RATE:g} expansions/s)",
        markdown_table(["objects", "obstacles", "median time to first [s]", "median expansions/s",
                        "median created nodes/s"], scaling),
        "## Certified gap J / LB of the default plans on hard instances (target ≤ 1.05 everywhere; "
        "bound ≤ 0.1 s median)",
        markdown_table(["n", "median tree", "worst tree", "median refined", "worst refined", "refined > 1.05",
                        "median bound time [s]", "worst bound time [s]", "median plan time [s]",
                        "worst plan time [s]"], [hard_row]),
    )
    return StudyReport(blocks, met)


STUDY = Study(
    name="planner", title="Informative tree planner", plan=plan, report=report,
    kinds={"planner": planner_trial, "planner_gap": gap_trial, "planner_scaling": scaling_trial,
           "planner_hard": hard_trial},
    packages=("numpy", "scipy", "shapely"),
    options=(StudyOption("iterations", int, "iterations of the anytime run on front (default 20000, quick 1000)"),),
)

__all__ = ["STUDY", "small_instance"]
