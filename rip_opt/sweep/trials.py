"""The trial kinds of the sweep engine: ``kind -> function(params, seed) -> Measured``.

Each function builds everything it needs (scenario, planner, IPOPT or cvxpy solver) from its JSON
parameters and seed, inside the process that runs it, and returns primitive values.  Kinds:

- ``ltl``: translate ``formula`` (or the ``family``/``size`` generator) to a Büchi automaton; values
  are its state and edge counts and whether it accepts a lasso drawn from the seed; timing the
  median translation time over ``repeats``.
- ``cbf_qp``: one seeded CBF-QP filter problem (:mod:`rip_opt.sweep.cbf_instances`) solved by
  ``method`` (``cvxpy-<SOLVER>``, ``fast-CLARABEL`` or ``closed-form``); timing the median of
  ``repeats`` calls after a warm-up call on another problem.
- ``planner``: the informative tree planner on a built-in scenario's first object.
- ``refine``: tree plan then refinement of :func:`rip_opt.informative.refine_instances.random_instance`
  with the IPOPT settings of ``refine`` (a mapping of :class:`rip_opt.params.refine.RefineParams` keys).
- ``mission``: :func:`rip_opt.run_mission` on a built-in scenario or, with ``random = true``, on the
  seeded random variant of ``scenario`` (:mod:`rip_opt.sweep.random_scenarios`).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from rip_opt.sweep.engine import Measured, TrialFunction
from rip_opt.sweep.errors import SweepError


def _take(params: Mapping[str, Any], allowed: set[str], kind: str) -> dict[str, Any]:
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise SweepError(f"{kind} trial: unknown parameter(s) {unknown}; allowed: {sorted(allowed)}")
    return dict(params)


def _median_time(call: Callable[[], Any], repeats: int) -> tuple[Any, float, float]:
    times, out = [], None
    for _ in range(max(1, int(repeats))):
        start = time.perf_counter()
        out = call()
        times.append(time.perf_counter() - start)
    return out, float(statistics.median(times)), float(min(times))


def ltl_formula(family: str, size: int) -> str:
    """The benchmark formula families: sequencing, coverage, recurrence, pick-and-place."""
    if family == "sequencing":
        text = f"a{size}"
        for i in range(size - 1, 0, -1):
            text = f"a{i} & F({text})"
        return f"F({text})"
    if family == "coverage":
        return " & ".join(f"F a{i}" for i in range(1, size + 1))
    if family == "recurrence":
        return " & ".join(f"GF a{i}" for i in range(1, size + 1))
    if family == "pick-and-place":
        return " & ".join(f"F(grasp(m{i}) & F release(m{i}, l{i}))" for i in range(1, size + 1))
    raise SweepError(f"unknown LTL family {family!r}; use sequencing, coverage, recurrence or pick-and-place")


def ltl_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Translate the formula; check acceptance of a lasso of random letters (prefix ≤ 3, cycle ≤ 3)."""
    from rip_opt.symbolic import translate

    p = _take(params, {"formula", "family", "size", "repeats"}, "ltl")
    formula = p.get("formula") or ltl_formula(str(p.get("family", "")), int(p.get("size", 0)))
    automaton, median, _ = _median_time(lambda: translate(formula), int(p.get("repeats", 1)))
    rng = np.random.default_rng(seed)
    atoms = sorted(automaton.atoms)

    def letter() -> frozenset[str]:
        return frozenset(a for a in atoms if rng.random() < 0.5)

    prefix = [letter() for _ in range(int(rng.integers(0, 4)))]
    cycle = [letter() for _ in range(int(rng.integers(1, 4)))]
    return Measured(values={"formula": formula, "states": automaton.n_states, "edges": automaton.n_edges,
                            "lasso": " ".join("{" + ",".join(sorted(x)) + "}" for x in prefix) + " | "
                            + " ".join("{" + ",".join(sorted(x)) + "}" for x in cycle),
                            "lasso_accepted": bool(automaton.accepts(prefix, cycle))},
                    timings={"translate_s": median})


def cbf_qp_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One seeded filter problem solved by one method (module docstring)."""
    from rip_opt.formulations import cbf_qp as cq
    from rip_opt.sweep.cbf_instances import cbf_instance, cbf_spec

    p = _take(params, {"method", "n_barriers", "repeats"}, "cbf_qp")
    method, k = str(p["method"]), int(p["n_barriers"])
    spec = cbf_spec(max(k, 1))
    inst = cbf_instance(k, seed)
    warm = cbf_instance(k, seed + 1_000_003)
    solve: Callable[..., Any]
    if method == "fast-CLARABEL":
        solve = cq.CbfQpFastPath(spec).solve
    elif method == "closed-form":
        if k != 1:
            raise SweepError("closed-form needs n_barriers = 1")
        solve = lambda *a: cq.solve_single_barrier_closed_form(spec, *a)  # noqa: E731
    elif method.startswith("cvxpy-"):
        name = method.removeprefix("cvxpy-")
        options: dict[str, Any] = {"output_flag": False} if name == "HIGHS" else {}
        solve = cq.CbfQpFilter(spec, solver=name, solver_options=options).solve
    else:
        raise SweepError(f"unknown CBF-QP method {method!r}; use cvxpy-<SOLVER>, fast-CLARABEL or closed-form")
    solve(warm.u_nom, warm.psi, warm.h, warm.grad_h)  # canonicalisation / first call kept out of the timing
    result, median, fastest = _median_time(lambda: solve(inst.u_nom, inst.psi, inst.h, inst.grad_h),
                                           int(p.get("repeats", 3)))
    rows = cq.assemble_rows(spec, inst.u_nom, inst.psi, inst.h, inst.grad_h)
    shortfall = rows.b[: rows.n_used] - rows.A[: rows.n_used] @ result.u
    implied = float(max(0.0, shortfall.max())) if rows.n_used else 0.0
    deviation = result.u - rows.u_nom
    objective = float(deviation @ (spec.weights * deviation) + spec.slack_penalty * implied)
    return Measured(values={"method": method, "n_barriers": k, "solver": str(result.solver),
                            "solve_status": str(result.status), "success": bool(result.ok),
                            "v": float(result.u[0]), "omega": float(result.u[1]), "slack": float(result.slack),
                            "objective": objective if result.ok else math.nan,
                            "cbf_violation": max(0.0, implied - float(result.slack)),
                            "iterations": int(result.iterations)},
                    timings={"solve_median_s": median, "solve_min_s": fastest})


def planner_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Plan for the first object of a built-in scenario with the ``planner`` overrides."""
    from rip_opt.belief import Belief
    from rip_opt.informative import InformativeTreePlanner
    from rip_opt.sim.mission import apply_overrides
    from rip_opt.world import load_scenario

    p = _take(params, {"scenario", "object", "planner"}, "planner")
    scenario = load_scenario(str(p.get("scenario", "front")))
    if p.get("planner"):
        scenario = apply_overrides(scenario, {"planner": p["planner"]})
    obj = str(p.get("object", scenario.objects[0].name))
    plan = InformativeTreePlanner.for_scenario(scenario).plan(
        scenario.robot.start_pose, Belief.from_objects(scenario.objects), obj, seed=seed)
    return Measured(values={"scenario": scenario.name, "object": obj, "plan_status": plan.status.value,
                            "cost": float(plan.cost), "log_det_cost": float(plan.log_det_cost),
                            "horizon": int(plan.horizon), "iterations": int(plan.iterations),
                            "nodes": int(plan.nodes), "stop_reason": plan.stop_reason},
                    timings={"plan_s": plan.time,
                             "first_feasible_s": math.nan if plan.time_to_first is None else plan.time_to_first})


def refine_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Tree plan of a seeded corridor instance, refined with the given IPOPT settings."""
    from rip_opt.informative.planner import InformativeTreePlanner
    from rip_opt.informative.refine import RefinementRecord, refine
    from rip_opt.informative.refine_instances import random_instance
    from rip_opt.params import from_table
    from rip_opt.params.planner import TreePlannerParams
    from rip_opt.params.refine import RefineParams

    p = _take(params, {"horizon", "tree_iterations", "refine"}, "refine")
    instance = random_instance(seed, int(p.get("horizon", 10)))
    settings = from_table(RefineParams, dict(p.get("refine", {})), "refine")
    tree_params = TreePlannerParams(max_iterations=int(p.get("tree_iterations", 300)), time_budget=60.0, seed=seed)
    planner = InformativeTreePlanner(instance.workspace, instance.camera, tree_params,
                                     robot_radius=instance.robot_radius, object_radii=instance.object_radii)
    tree = planner.plan(instance.start, instance.belief, instance.object_id)
    start = time.perf_counter()
    out = refine(tree, instance.workspace, instance.camera, instance.belief, robot_radius=instance.robot_radius,
                 object_radii=instance.object_radii, params=settings)
    refine_time = time.perf_counter() - start
    record = RefinementRecord.of(out)
    return Measured(values={"instance": instance.name, "tree_status": tree.status.value,
                            "tree_cost": float(tree.cost), "tree_horizon": int(tree.horizon),
                            "returned_cost": float(out.cost), "returned_horizon": int(out.horizon),
                            "outcome": record.outcome.value, "ipopt_status": record.ipopt_status,
                            "ipopt_iterations": int(record.ipopt_iterations)},
                    timings={"ipopt_s": float(record.ipopt_time), "refine_s": refine_time,
                             "tree_s": float(tree.time)})


def mission_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One mission; with ``random`` the scenario is the seeded random variant of ``scenario``."""
    from rip_opt.sim.mission import run_mission
    from rip_opt.sweep.random_scenarios import random_scenario
    from rip_opt.world import load_scenario

    p = _take(params, {"scenario", "random", "overrides", "randomisation"}, "mission")
    name = str(p.get("scenario", "front"))
    randomisation = dict(p.get("randomisation", {}))
    scenario = random_scenario(name, seed, **randomisation) if p.get("random") else load_scenario(name)
    result = run_mission(scenario, seed=seed, **dict(p.get("overrides", {})))
    grasps = [a for a in result.actions if a.kind == "grasp" and a.success]
    in_ellipse = [a.truth_in_3sigma for a in grasps if a.truth_in_3sigma is not None]
    counts = {c: sum(1 for r in result.replans if r.condition == c)
              for c in ("uncertainty", "mean_shift", "invalid_waypoint")}
    return Measured(values={"scenario": result.scenario, "success": bool(result.success),
                            "mission_status": result.status, "reason": result.reason,
                            "actions": len(result.actions),
                            "failed_actions": sum(not a.success for a in result.actions),
                            "grasps": len(grasps), "replans": len(result.replans),
                            **{f"replans_{c}": n for c, n in counts.items()},
                            "fix_actions": sum(1 for a in result.actions if a.fix),
                            "grasps_in_3sigma": sum(bool(x) for x in in_ellipse),
                            "grasps_checked": len(in_ellipse),
                            "min_clearance": float(result.min_clearance_overall),
                            "path_length": float(result.path_length), "sim_time": float(result.sim_time),
                            "filter_interventions": int(result.filter_interventions)},
                    timings={"mission_s": float(result.wall_time)})


TRIAL_KINDS: Mapping[str, TrialFunction] = MappingProxyType({
    "ltl": ltl_trial,
    "cbf_qp": cbf_qp_trial,
    "planner": planner_trial,
    "refine": refine_trial,
    "mission": mission_trial,
})
"""Read-only registry of the trial kinds."""

__all__ = ["TRIAL_KINDS", "ltl_formula"]
