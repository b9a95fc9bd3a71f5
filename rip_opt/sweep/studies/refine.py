"""Refinement of informative tree plans (docs/concepts/informative-planning.md#refinement,
docs/concepts/missions.md#benchmarks): ``rip-opt bench refine``, benchmarks/bench_refine.py.

One trial (kind ``refine``) = one seeded corridor instance
(:func:`rip_opt.informative.refine_instances.random_instance`; the object starts about
``range + 0.8 · step · F`` away at nominal horizon ``F``): the tree planner plans (seed = instance
seed), then ``planner.refine`` (:func:`rip_opt.informative.refine.refine_with_planner`) refines
with the ``refine`` settings (keys of :class:`rip_opt.params.refine.RefineParams`).  Its row holds
the tree's and the returned plan's exact paper cost ``J = Σ det Σ_i(k+1)``, ``Σ log det Σ_i(k+1)``,
horizon and final det, the refined candidate's ``Σ log det`` at the tree's horizon (before trailing
waypoints are dropped, term for term comparable with the tree's), the outcome, IPOPT's status,
iterations and time (all continuation stages), the refine and tree times, and the straight-run
bound ``⌈(‖x0 − μ‖ − range)/δ⌉`` (:func:`rip_opt.informative.refine.steps_lower_bound`).

Config groups:

- ``F<h>/default``: refine defaults at nominal horizons 10, 20, 40 (quick 10, 20).  Per horizon the
  report gives the acceptance rate, the median reduction ``1 − J_ret/J_tree`` with its quartiles,
  the share of instances whose refined ``Σ log det`` (same horizon) is below the tree's, the median
  IPOPT, refine and tree times, and ``1 − bound/F_tree`` (about the largest reduction any refinement
  could reach) with the share of returned plans at the bound.  Targets: median reduction ≥ 10 %,
  ``Σ log det`` lower on ≥ 90 % of instances, IPOPT ≤ 0.2 s median at horizon 20.
- ``F<h>/first_start`` (``ablation``): the same with the second start off (``horizon_reduction = false``).
- ``hard/default`` (kind ``refine_hard``): the default planner and refinement on the seeded hard
  instances of :mod:`rip_opt.informative.hard_instances` (24; quick 3), with the certified lower
  bound ``LB`` (:mod:`rip_opt.informative.lower_bound`): the report gives the certified gaps
  ``J_tree / LB`` and ``J_refined / LB`` (median, worst; target ≤ 1.05 on every instance) and the
  tree, refined and bound values side by side.
- ``F<h>/<solver>/tol=<t>/<warm|cold>`` (``settings``; on by default): IPOPT linear solvers that load
  (MUMPS ships with CasADi), tolerances, warm vs cold start, reported as a solver table (success =
  IPOPT converged, shift 1e-2 s, failures charged 10 s).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rip_opt.sweep.errors import SweepError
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
    solver_table,
    take,
    verdict,
)
from rip_opt.sweep.trial import Measured, TrialConfig

SHIFT_S = 1e-2
FAIL_TIME_S = 10.0
TARGET_REDUCTION = 0.10
TARGET_LOG_DET_SHARE = 0.90
TARGET_IPOPT_F20_S = 0.2
TARGET_CERTIFIED_GAP = 1.05


def refine_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Tree plan of a seeded corridor instance, refined with the given settings (module docstring)."""
    from rip_opt.informative.planner import InformativeTreePlanner
    from rip_opt.informative.refine import steps_lower_bound
    from rip_opt.informative.refine_instances import random_instance
    from rip_opt.params import from_table
    from rip_opt.params.planner import TreePlannerParams
    from rip_opt.params.refine import RefineParams

    p = take(params, {"horizon", "tree_iterations", "refine"}, "refine")
    instance = random_instance(seed, int(p.get("horizon", 10)))
    settings = from_table(RefineParams, dict(p.get("refine", {})), "refine")
    tree_params = TreePlannerParams(max_iterations=int(p.get("tree_iterations", 300)), time_budget=60.0, seed=seed)
    planner = InformativeTreePlanner(instance.workspace, instance.camera, tree_params,
                                     robot_radius=instance.robot_radius, object_radii=instance.object_radii)
    tree = planner.plan(instance.start, instance.belief, instance.object_id)
    start = time.perf_counter()
    out = planner.refine(tree, instance.belief, params=settings)
    refine_time = time.perf_counter() - start
    record = out.refinement
    assert record is not None  # refine always records what it did
    bound = steps_lower_bound(instance.start, instance.belief.mean[0], instance.camera.sensing_range,
                              tree_params.step)
    return Measured(values={"instance": instance.name, "tree_status": tree.status.value,
                            "tree_cost": float(tree.cost), "tree_log_det_cost": float(tree.log_det_cost),
                            "tree_horizon": int(tree.horizon), "tree_final_det": float(tree.final_det),
                            "steps_bound": int(bound),
                            "returned_cost": float(out.cost), "returned_log_det_cost": float(out.log_det_cost),
                            "returned_horizon": int(out.horizon), "returned_final_det": float(out.final_det),
                            "log_det_cost_same_horizon": float(record.candidate_log_det_cost_full
                                                               if record.accepted else tree.log_det_cost),
                            "outcome": record.outcome.value,
                            "ipopt_status": record.ipopt_status.text,
                            "ipopt_iterations": int(record.ipopt_iterations)},
                    timings={"ipopt_s": float(record.ipopt_time), "refine_s": refine_time,
                             "tree_s": float(tree.time)})


def hard_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """The default planner and refinement on the hard instance ``seed``; the certified gaps ``J / LB``."""
    from rip_opt.informative.hard_instances import hard_instance
    from rip_opt.informative.planner import InformativeTreePlanner
    from rip_opt.params import from_table
    from rip_opt.params.refine import RefineParams

    p = take(params, {"refine"}, "refine_hard")
    instance = hard_instance(seed)
    planner = InformativeTreePlanner(instance.workspace, instance.camera, instance.params,
                                     robot_radius=instance.robot_radius, object_radii=instance.object_radii)
    tree = planner.plan(instance.start, instance.belief, instance.target, seed=seed)
    start = time.perf_counter()
    out = planner.refine(tree, instance.belief, params=from_table(RefineParams, dict(p.get("refine", {})), "refine"))
    refine_time = time.perf_counter() - start
    record = out.refinement
    assert record is not None  # refine always records what it did
    return Measured(values={"objects": instance.n_objects, "walls": instance.n_walls,
                            "tree_status": tree.status.value, "tree_cost": float(tree.cost),
                            "returned_cost": float(out.cost), "lower_bound": float(record.lower_bound),
                            "tree_gap": float(record.tree_gap), "refined_gap": float(record.certified_gap),
                            "tree_horizon": int(tree.horizon), "returned_horizon": int(out.horizon),
                            "bound_horizon": -1 if tree.min_horizon is None else int(tree.min_horizon),
                            "outcome": record.outcome.value,
                            "ipopt_status": record.ipopt_status.text},
                    timings={"tree_s": float(tree.time), "refine_s": refine_time, "bound_s": float(tree.bound_time),
                             "ipopt_s": float(record.ipopt_time)})


_PROBE = """
import sys, casadi
from rip_opt.formulations.info_refine import SUCCESS_STATUSES
x = casadi.MX.sym("x")
solver = casadi.nlpsol("probe", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"ipopt.linear_solver": sys.argv[1],
                       "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False})
solver(x0=0.0)
sys.exit(0 if solver.stats().get("return_status") in SUCCESS_STATUSES else 3)
"""


def linear_solver_loads(name: str) -> bool:
    """Whether IPOPT (through CasADi) can use ``name``: a one-variable NLP solved in a child process.

    A child process because some missing HSL solvers end the whole process when IPOPT loads them.
    """
    import subprocess
    import sys

    try:
        done = subprocess.run([sys.executable, "-c", _PROBE, name], capture_output=True, timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def plan(settings: StudySettings) -> StudyPlan:
    """Defaults per horizon, optionally the second-start ablation and the IPOPT settings grid."""
    from rip_opt.params.refine import LINEAR_SOLVERS

    quick = settings.quick
    horizons = settings.int_list("horizons", (10, 20) if quick else (10, 20, 40))
    iterations = int(settings.option("tree_iterations", 300 if quick else 2000))
    if iterations < 1 or min(horizons) < 1:
        raise SweepError("--horizons and --tree-iterations must be positive")
    seeds = settings.seed_range(3, 20)
    configs = [TrialConfig.of("refine", f"F{h}/default", horizon=h, tree_iterations=iterations, refine={})
               for h in horizons]
    if settings.option("ablation", False):
        configs += [TrialConfig.of("refine", f"F{h}/first_start", horizon=h, tree_iterations=iterations,
                                   refine={"horizon_reduction": False}) for h in horizons]
    note = (f"{len(seeds)} seeded instances per configuration, tree planner {iterations} iterations (seed = "
            "instance seed).")
    if not settings.option("no_settings", False):
        tried = ("mumps",) if quick else LINEAR_SOLVERS
        solvers = [s for s in tried if linear_solver_loads(s)]
        if not solvers:
            raise SweepError("IPOPT cannot load any linear solver (not even MUMPS): check the CasADi installation")
        tols = (1e-4, 1e-6) if quick else (1e-4, 1e-6, 1e-8)
        for h in horizons[:1] if quick else horizons[:2]:
            for solver in solvers:
                for tol in tols:
                    for warm in (True, False):
                        cid = f"F{h}/{solver}/tol={tol:g}/{'warm' if warm else 'cold'}"
                        configs.append(TrialConfig.of("refine", cid, horizon=h, tree_iterations=iterations,
                                                      refine={"linear_solver": solver, "tol": tol,
                                                              "warm_start": warm}))
        missing = [s for s in tried if s not in solvers]
        note += f" Linear solvers that load: {solvers} (tried, not available: {missing})."
    hard = StudyPlan.product([TrialConfig.of("refine_hard", "hard/default", refine={})], settings.seed_range(3, 24),
                             "Hard instances: rip_opt.informative.hard_instances, one per seed, default planner.")
    return StudyPlan.product(configs, seeds, note) + hard


def summarise(rows: Sequence[Row], setting: str = "default") -> dict[int, dict[str, float]]:
    """Per nominal horizon, over the instances whose tree plan succeeded, the figures of ``F<h>/<setting>``."""
    out: dict[int, dict[str, float]] = {}
    mine = [r for r in ok_rows(rows) if r["kind"] == "refine" and r["config_id"].split("/", 1)[1] == setting
            and r["tree_status"] == "success"]
    for horizon in sorted({int(r["config_id"].split("/")[0][1:]) for r in mine}):
        pairs = [r for r in mine if r["config_id"] == f"F{horizon}/{setting}"]
        out[horizon] = _figures(pairs)
    if mine:
        out[0] = _figures(mine)  # all horizons pooled
    return out


def _figures(rows: Sequence[Row]) -> dict[str, float]:
    tree_cost = np.array([as_float(r["tree_cost"]) for r in rows])
    reduction = 1.0 - np.array([as_float(r["returned_cost"]) for r in rows]) / tree_cost
    lower = [as_float(r["log_det_cost_same_horizon"]) < as_float(r["tree_log_det_cost"]) for r in rows]
    tree_f = np.array([as_float(r["tree_horizon"]) for r in rows])
    bound = np.array([as_float(r["steps_bound"]) for r in rows])
    return {
        "n": len(rows), "tree_F": float(np.median(tree_f)),
        "accepted": float(np.mean([r["outcome"] == "accepted" for r in rows])),
        "reduction_median": float(np.median(reduction)), "reduction_q25": float(np.quantile(reduction, 0.25)),
        "reduction_q75": float(np.quantile(reduction, 0.75)), "log_det_lower": float(np.mean(lower)),
        "ipopt_median": median(as_float(r["wall_ipopt_s"]) for r in rows if r["ipopt_status"]),
        "refine_median": median(as_float(r["wall_refine_s"]) for r in rows),
        "tree_median": median(as_float(r["wall_tree_s"]) for r in rows),
        "bound_reduction_median": float(np.median(1.0 - bound / tree_f)),
        "at_bound": float(np.mean([as_float(r["returned_horizon"]) == b for r, b in zip(rows, bound, strict=True)])),
    }


def _default_blocks(rows: Sequence[Row]) -> tuple[list[str], bool | None]:
    summary = summarise(rows)
    pooled = summary.pop(0, None)
    if pooled is None:
        return [], None
    table = [[f"F{h}", s["n"], s["tree_F"], f"{100 * s['accepted']:.0f} %",
              f"{100 * s['reduction_median']:.1f} % [{100 * s['reduction_q25']:.1f}, {100 * s['reduction_q75']:.1f}]",
              f"{100 * s['log_det_lower']:.0f} %", s["ipopt_median"], s["refine_median"], s["tree_median"],
              f"{100 * s['bound_reduction_median']:.1f} %", f"{100 * s['at_bound']:.0f} %"]
             for h, s in summary.items()]
    f20 = summary.get(20, {}).get("ipopt_median", math.nan)
    checks = [pooled["reduction_median"] >= TARGET_REDUCTION, pooled["log_det_lower"] >= TARGET_LOG_DET_SHARE]
    if 20 in summary:
        checks.append(f20 <= TARGET_IPOPT_F20_S)
        ipopt_line = f"IPOPT median at F = 20: {f20:.3f} s (target ≤ {TARGET_IPOPT_F20_S} s: {verdict(checks[2])}); "
    else:
        ipopt_line = "IPOPT at F = 20: not run; "
    blocks = [
        "Refine defaults. Reduction = 1 − J_returned / J_tree with J = Σ det Σ_i (paper's cost), median "
        "[quartiles], over the instances whose tree plan succeeded; Σ log det compared at the tree's horizon "
        "(refined candidate before dropping trailing waypoints). Times in seconds: IPOPT (all continuation "
        "stages), the whole refine call, the tree planner.",
        markdown_table(["F nominal", "n", "tree F (median)", "accepted", "J reduction", "Σ log det lower",
                        "IPOPT (s)", "refine (s)", "tree (s)", "1 − bound/F_tree", "at bound"], table),
        f"All horizons: median reduction {100 * pooled['reduction_median']:.1f} % (target ≥ "
        f"{100 * TARGET_REDUCTION:.0f} %: {verdict(checks[0])}); Σ log det lower on "
        f"{100 * pooled['log_det_lower']:.0f} % (target ≥ {100 * TARGET_LOG_DET_SHARE:.0f} %: {verdict(checks[1])}); "
        f"{ipopt_line}refine/tree time ratio (medians) {pooled['refine_median'] / pooled['tree_median']:.2f}.",
    ]
    first = summarise(rows, "first_start")
    first_pooled = first.pop(0, None)
    if first_pooled is not None:
        blocks.append("Same seeds, second start off (`horizon_reduction = false`): median J reduction " + ", ".join(
            f"F {h}: {100 * s['reduction_median']:.1f} % [{100 * s['reduction_q25']:.1f}, "
            f"{100 * s['reduction_q75']:.1f}], IPOPT {s['ipopt_median']:.3g} s" for h, s in first.items())
            + f"; all horizons {100 * first_pooled['reduction_median']:.1f} %.")
    return blocks, all(checks)


def _settings_blocks(rows: Sequence[Row]) -> list[str]:
    from rip_opt.formulations.info_refine import SUCCESS_STATUSES

    grid = [r for r in ok_rows(rows) if r["kind"] == "refine" and r["tree_status"] == "success"
            and r["config_id"].count("/") == 3]
    if not grid:
        return []
    groups: dict[str, dict[str, list[tuple[bool, float]]]] = {}
    extra: dict[str, list[tuple[bool, float]]] = {}
    for r in grid:
        horizon, setting = r["config_id"].split("/", 1)
        groups.setdefault(horizon, {}).setdefault(setting, []).append(
            (r["ipopt_status"] in SUCCESS_STATUSES, as_float(r["wall_ipopt_s"])))
        extra.setdefault(r["config_id"], []).append(
            (r["outcome"] == "accepted", 1.0 - as_float(r["returned_cost"]) / as_float(r["tree_cost"])))
    table = solver_table(groups, SHIFT_S, FAIL_TIME_S)
    for line in table:
        outcomes = extra[f"{line[0]}/{line[1]}"]
        line += [f"{100 * np.mean([a for a, _ in outcomes]):.0f} %", median(x for _, x in outcomes)]
    return [f"IPOPT settings: time over all continuation stages; shift {SHIFT_S:g} s, failures charged "
            f"{FAIL_TIME_S:g} s; ratio = sgm / best sgm at the same horizon; success = IPOPT converged. "
            "Reduction = 1 − J_returned / J_tree (median).",
            markdown_table(["horizon", "setting", "n", "IPOPT converged", "median IPOPT (s)", "sgm (s)",
                            "sgm ratio", "accepted", "median reduction"], table)]


def _hard_blocks(rows: Sequence[Row]) -> tuple[list[str], bool | None]:
    hard = [r for r in ok_rows(rows) if r["kind"] == "refine_hard" and r["tree_status"] == "success"]
    if not hard:
        return [], None
    tree_gap = np.array([as_float(r["tree_gap"]) for r in hard])
    refined_gap = np.array([as_float(r["refined_gap"]) for r in hard])
    met = bool(np.all(refined_gap <= TARGET_CERTIFIED_GAP))
    table = [[r["seed"], r["objects"], r["walls"], f"{as_float(r['lower_bound']):.5g}",
              f"{as_float(r['tree_cost']):.5g}", f"{as_float(r['returned_cost']):.5g}",
              f"{as_float(r['tree_gap']):.4f}", f"{as_float(r['refined_gap']):.4f}", r["outcome"]] for r in hard]
    return [
        f"Certified gap J / LB on {len(hard)} hard instances (noisy camera, correlated priors, walls across the "
        "line of sight; LB = rip_opt.informative.lower_bound for moves ≤ the refinement's step): tree median "
        f"{np.median(tree_gap):.4f}, worst {np.max(tree_gap):.4f}; refined median {np.median(refined_gap):.4f}, "
        f"worst {np.max(refined_gap):.4f} (target ≤ {TARGET_CERTIFIED_GAP} on every instance: {verdict(met)}); "
        f"share of refined plans within 1 % of the bound {100 * np.mean(refined_gap <= 1.01):.0f} %; median bound "
        f"time {median(as_float(r['wall_bound_s']) for r in hard):.3f} s, median refine time "
        f"{median(as_float(r['wall_refine_s']) for r in hard):.3f} s.",
        markdown_table(["seed", "objects", "walls", "LB", "J tree", "J refined", "tree J/LB", "refined J/LB",
                        "outcome"], table),
    ], met


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """The defaults table with its targets, the ablation line, the IPOPT settings table, the hard instances."""
    blocks, met = _default_blocks(rows)
    hard_blocks, hard_met = _hard_blocks(rows)
    checks = [m for m in (met, hard_met) if m is not None]
    return StudyReport(tuple(blocks + _settings_blocks(rows) + hard_blocks), all(checks) if checks else None)


STUDY = Study(
    name="refine", title="Refinement of informative tree plans", plan=plan, report=report,
    kinds={"refine": refine_trial, "refine_hard": hard_trial}, packages=("numpy", "scipy", "shapely", "casadi"),
    options=(StudyOption("horizons", str, "comma-separated nominal horizons (default 10,20,40; quick 10,20)"),
             StudyOption("tree_iterations", int, "tree planner iterations (default 2000, quick 300)"),
             StudyOption("ablation", bool, "also refine with the second start switched off (F<h>/first_start)"),
             StudyOption("no_settings", bool, "skip the IPOPT settings grid")),
)
