"""The benchmark suites run through the sweep engine (``rip-opt bench …``).

Each suite builds its :class:`~rip_opt.sweep.engine.TrialConfig` list and seeds (``quick``: a few
trials that finish in seconds), runs them with :func:`~rip_opt.sweep.engine.run_sweep` into
``<out_dir>/sweep_<suite>[_quick].csv`` (resumable) and writes a markdown report next to it with the
machine, versions and date.  Solver comparisons (``cbf-qp``, ``refine``) report, per group, the
success rate, the median time and the shifted geometric mean of time with failures charged
``FAIL_TIME_S``, divided by the best method's (qpbenchmark's way).

- ``cbf-qp``: every installed cvxpy solver that accepts the filter QP (Clarabel, OSQP, SCS, ECOS,
  PROXQP, … as installed), the Clarabel fast path, and the closed form on one-barrier problems
  whose input bounds do not bind; deviation of each input from cvxpy-Clarabel's.
- ``refine``: IPOPT linear solvers that load (MUMPS ships with CasADi), tolerances, warm vs cold
  start; refine success = IPOPT converged (``Solve_Succeeded``/``Solved_To_Acceptable_Level``).
- ``planner``: the tree planner on ``front`` at several iteration budgets (anytime cost) and with
  ``stop_at_first`` (time to the first feasible plan).
- ``ltl``: translation of the formula families of benchmarks/bench_ltl.py.
- ``missions``: the Monte Carlo study, ``≥ 200`` seeds per scenario family, each seed a random
  variant (:mod:`rip_opt.sweep.random_scenarios`) of the family's base scenario.
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rip_opt.sweep.engine import SweepSummary, TrialConfig, run_sweep
from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.report import (
    as_bool,
    as_float,
    markdown_table,
    run_header,
    shifted_geometric_mean,
    write_markdown,
)
from rip_opt.sweep.results_file import read_rows

SUITES = ("cbf-qp", "refine", "planner", "ltl", "missions")
FAIL_TIME_S = {"cbf-qp": 1.0, "refine": 10.0}
SHIFT_S = {"cbf-qp": 1e-4, "refine": 1e-2}
MISSION_FAMILIES = ("front", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint")
IPOPT_CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

Row = dict[str, str]


@dataclass(frozen=True)
class SuiteOutput:
    """Paths written by :func:`run_suite` and the sweep's summary."""

    csv: Path
    markdown: Path
    sweep: SweepSummary


@dataclass(frozen=True)
class Plan:
    configs: tuple[TrialConfig, ...]
    seeds: tuple[int, ...]
    note: str


# --------------------------------------------------------------------------- plans


def _cbf_plan(quick: bool, n_seeds: int | None) -> Plan:
    from rip_opt.formulations.cbf_qp import qp_capable_solvers
    from rip_opt.sweep.cbf_instances import cbf_spec

    counts = (1, 4, 12)
    methods = [f"cvxpy-{name}" for name in qp_capable_solvers(cbf_spec(max(counts)))] + ["fast-CLARABEL"]
    repeats = 3 if quick else 7
    configs = [TrialConfig.of("cbf_qp", f"{m}/k{k}", method=m, n_barriers=k, repeats=repeats)
               for k in counts for m in methods]
    configs += [TrialConfig.of("cbf_qp", "closed-form/k1", method="closed-form", n_barriers=1, repeats=repeats)]
    seeds = tuple(range(n_seeds or (3 if quick else 100)))
    return Plan(tuple(configs), seeds, f"{len(seeds)} problems per barrier count, median of {repeats} calls each.")


_PROBE = """
import sys, casadi
x = casadi.MX.sym("x")
solver = casadi.nlpsol("probe", "ipopt", {"x": x, "f": (x - 1) ** 2}, {"ipopt.linear_solver": sys.argv[1],
                       "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False})
solver(x0=0.0)
sys.exit(0 if solver.stats().get("return_status") in ("Solve_Succeeded", "Solved_To_Acceptable_Level") else 3)
"""


def _linear_solver_loads(name: str) -> bool:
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


def _refine_plan(quick: bool, n_seeds: int | None) -> Plan:
    from rip_opt.params.refine import LINEAR_SOLVERS

    solvers = [s for s in (("mumps",) if quick else LINEAR_SOLVERS) if _linear_solver_loads(s)]
    if not solvers:
        raise SweepError("IPOPT cannot load any linear solver (not even MUMPS): check the CasADi installation")
    tols = (1e-4, 1e-6) if quick else (1e-4, 1e-6, 1e-8)
    horizons = (10,) if quick else (10, 20)
    configs = []
    for horizon in horizons:
        for solver in solvers:
            for tol in tols:
                for warm in (True, False):
                    cid = f"F{horizon}/{solver}/tol={tol:g}/{'warm' if warm else 'cold'}"
                    configs.append(TrialConfig.of("refine", cid, horizon=horizon, tree_iterations=300,
                                                  refine={"linear_solver": solver, "tol": tol, "warm_start": warm}))
    seeds = tuple(range(n_seeds or (2 if quick else 20)))
    tried = ("mumps",) if quick else LINEAR_SOLVERS
    missing = [s for s in tried if s not in solvers]
    return Plan(tuple(configs), seeds, f"Linear solvers that load: {solvers} (tried, not available: {missing}).")


def _planner_plan(quick: bool, n_seeds: int | None) -> Plan:
    budgets = (200, 1000) if quick else (200, 1000, 3000, 10000)
    configs = [TrialConfig.of("planner", f"front/iterations={b}", scenario="front",
                              planner={"max_iterations": b, "time_budget": 60.0}) for b in budgets]
    configs.append(TrialConfig.of("planner", "front/stop_at_first", scenario="front",
                                  planner={"stop_at_first": True, "time_budget": 10.0}))
    seeds = tuple(range(n_seeds or (2 if quick else 20)))
    return Plan(tuple(configs), seeds, "Informative tree planner on front, object m1.")


def _ltl_plan(quick: bool, n_seeds: int | None) -> Plan:
    top = 4 if quick else 6
    sizes = {"sequencing": range(2, top + 1), "coverage": range(2, top), "recurrence": range(2, top),
             "pick-and-place": range(1, 3 if quick else 5)}
    configs = [TrialConfig.of("ltl", f"{family}-{n}", family=family, size=n, repeats=3 if quick else 9)
               for family, ns in sizes.items() for n in ns]
    seeds = tuple(range(n_seeds or (1 if quick else 5)))
    return Plan(tuple(configs), seeds, "Each seed also checks acceptance of one random lasso.")


def _missions_plan(quick: bool, n_seeds: int | None, families: Sequence[str] | None = None) -> Plan:
    if quick:
        chosen = tuple(families or ("front",))
        overrides = {"planner": {"time_budget": 0.5}}
    else:
        chosen = tuple(families or MISSION_FAMILIES)
        overrides = {}
    configs = [TrialConfig.of("mission", f"{f}/random", scenario=f, random=True, overrides=overrides)
               for f in chosen]
    seeds = tuple(range(n_seeds or (2 if quick else 200)))
    return Plan(tuple(configs), seeds, f"{len(seeds)} seeds per family; each seed is a random variant of the "
                f"family's scenario (random unknown obstacles, prior mean drawn from the prior). "
                f"Overrides: {overrides or 'none'}.")


# --------------------------------------------------------------------------- reports


def _ok(rows: Sequence[Row]) -> list[Row]:
    return [r for r in rows if r["status"] == "ok"]


def _median(values: Sequence[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return float(statistics.median(finite)) if finite else math.nan


def solver_table(groups: dict[str, dict[str, list[tuple[bool, float]]]], shift: float,
                 fail_time: float) -> list[list[object]]:
    """Rows ``group, method, n, success %, median time, sgm, sgm / best sgm`` (failures at ``fail_time``)."""
    table: list[list[object]] = []
    for group, methods in groups.items():
        stats = {}
        for method, outcomes in methods.items():
            charged = [t if ok else fail_time for ok, t in outcomes]
            stats[method] = (len(outcomes), float(np.mean([ok for ok, _ in outcomes])),
                             _median([t for ok, t in outcomes if ok]), shifted_geometric_mean(charged, shift))
        best = min(s[3] for s in stats.values())
        for method, (n, success, median, sgm) in stats.items():
            table.append([group, method, n, f"{100 * success:.0f} %", median, sgm, sgm / best])
    return table


def _cbf_report(rows: Sequence[Row]) -> list[str]:
    ok = _ok(rows)
    reference = {(r["n_barriers"], r["seed"]): r for r in ok if r["method"] == "cvxpy-CLARABEL"}
    groups: dict[str, dict[str, list[tuple[bool, float]]]] = {}
    deviation: dict[tuple[str, str], float] = {}
    for r in ok:
        if r["method"] == "closed-form" and r["solve_status"] == "not_applicable":
            continue
        key = f"{r['n_barriers']} barriers"
        groups.setdefault(key, {}).setdefault(r["method"], []).append(
            (as_bool(r["success"]), as_float(r["wall_solve_median_s"])))
        ref = reference.get((r["n_barriers"], r["seed"]))
        if ref is not None and as_bool(r["success"]) and as_bool(ref["success"]):
            d = max(abs(as_float(r["v"]) - as_float(ref["v"])), abs(as_float(r["omega"]) - as_float(ref["omega"])))
            deviation[(key, r["method"])] = max(deviation.get((key, r["method"]), 0.0), d)
    table = solver_table(groups, SHIFT_S["cbf-qp"], FAIL_TIME_S["cbf-qp"])
    for line in table:
        line[4] = float(line[4]) * 1e6  # type: ignore[arg-type]
        line[5] = float(line[5]) * 1e6  # type: ignore[arg-type]
        line.append(deviation.get((str(line[0]), str(line[1])), math.nan))
    return [f"Shifted geometric mean with shift {SHIFT_S['cbf-qp']:g} s, failures charged "
            f"{FAIL_TIME_S['cbf-qp']:g} s; ratio = sgm / best sgm of the same barrier count. closed-form: "
            "one-barrier problems where no input bound binds only.",
            markdown_table(["group", "method", "n", "success", "median (µs)", "sgm (µs)", "sgm ratio",
                            "max |u − u_clarabel|"], table)]


def _refine_report(rows: Sequence[Row]) -> list[str]:
    ok = [r for r in _ok(rows) if r["tree_status"] == "success"]
    groups: dict[str, dict[str, list[tuple[bool, float]]]] = {}
    extra: dict[str, list[tuple[bool, float]]] = {}
    for r in ok:
        horizon, setting = r["config_id"].split("/", 1)
        converged = r["ipopt_status"] in IPOPT_CONVERGED
        groups.setdefault(horizon, {}).setdefault(setting, []).append((converged, as_float(r["wall_ipopt_s"])))
        reduction = 1.0 - as_float(r["returned_cost"]) / as_float(r["tree_cost"])
        extra.setdefault(r["config_id"], []).append((r["outcome"] == "accepted", reduction))
    table = solver_table(groups, SHIFT_S["refine"], FAIL_TIME_S["refine"])
    for line in table:
        mine = extra[f"{line[0]}/{line[1]}"]
        line += [f"{100 * np.mean([a for a, _ in mine]):.0f} %", _median([x for _, x in mine])]
    return [f"IPOPT time over all continuation stages; shift {SHIFT_S['refine']:g} s, failures charged "
            f"{FAIL_TIME_S['refine']:g} s; ratio = sgm / best sgm at the same horizon. Reduction = "
            "1 − J_returned / J_tree (median).",
            markdown_table(["horizon", "setting", "n", "IPOPT converged", "median IPOPT (s)", "sgm (s)",
                            "sgm ratio", "accepted", "median reduction"], table)]


def _planner_report(rows: Sequence[Row]) -> list[str]:
    table = []
    for cid in dict.fromkeys(r["config_id"] for r in rows):
        mine = [r for r in _ok(rows) if r["config_id"] == cid]
        solved = [r for r in mine if r["plan_status"] == "success"]
        table.append([cid, len(mine), f"{100 * len(solved) / max(len(mine), 1):.0f} %",
                      _median([as_float(r["cost"]) for r in solved]),
                      _median([as_float(r["wall_first_feasible_s"]) for r in mine]),
                      _median([as_float(r["wall_plan_s"]) for r in mine])])
    return ["Median cost over the successful plans (cost J = Σ det Σ_i(k+1)).",
            markdown_table(["setting", "n", "success", "median cost", "median first feasible (s)",
                            "median plan time (s)"], table)]


def _ltl_report(rows: Sequence[Row]) -> list[str]:
    table = []
    for cid in dict.fromkeys(r["config_id"] for r in rows):
        mine = [r for r in _ok(rows) if r["config_id"] == cid]
        if mine:
            table.append([cid, mine[0]["states"], mine[0]["edges"],
                          _median([as_float(r["wall_translate_s"]) for r in mine]),
                          f"{sum(as_bool(r['lasso_accepted']) for r in mine)}/{len(mine)}"])
    return [markdown_table(["instance", "states", "edges", "median translate (s)", "random lassos accepted"],
                           table)]


def mission_stats(rows: Sequence[Row]) -> list[list[object]]:
    """Per family: n, success rate, mean replans (total and per condition), Fix actions, clearance, …"""
    table: list[list[object]] = []
    for cid in dict.fromkeys(r["config_id"] for r in rows):
        mine = [r for r in rows if r["config_id"] == cid]
        ran = _ok(mine)
        if not ran:
            table.append([cid, len(mine), *[math.nan] * 14, f"{len(mine)} trial errors"])
            continue

        def mean(col: str, data: Sequence[Row] = ran) -> float:
            return float(np.mean([as_float(r[col]) for r in data]))

        checked = sum(int(r["grasps_checked"]) for r in ran)
        reasons = Counter(r["mission_status"] for r in ran if not as_bool(r["success"]))
        table.append([
            cid, len(mine), float(np.mean([as_bool(r["success"]) for r in ran])), mean("actions"), mean("replans"),
            mean("replans_uncertainty"), mean("replans_mean_shift"), mean("replans_invalid_waypoint"),
            mean("fix_actions"), min(as_float(r["min_clearance"]) for r in ran),
            _median([as_float(r["min_clearance"]) for r in ran]), _median([as_float(r["path_length"]) for r in ran]),
            _median([as_float(r["sim_time"]) for r in ran]), _median([as_float(r["wall_mission_s"]) for r in ran]),
            sum(int(r["grasps_in_3sigma"]) for r in ran) / checked if checked else math.nan,
            ", ".join(f"{k}: {v}" for k, v in reasons.most_common()) + (
                f"; trial errors: {len(mine) - len(ran)}" if len(ran) < len(mine) else ""),
        ])
    return table


MISSION_COLUMNS = ("family", "n", "success rate", "actions", "replans", "(i) uncertainty", "(ii) mean shift",
                   "(iii) invalid waypoint", "Fix actions", "min clearance", "median clearance",
                   "median path (m)", "median sim time (s)", "median wall (s)", "grasps in 3σ", "failures")


def _missions_report(rows: Sequence[Row]) -> list[str]:
    return ["Means per mission unless marked median; clearance in m; 'grasps in 3σ' = fraction of successful "
            "grasps whose true object lay in the belief's 3-σ ellipse.",
            markdown_table(list(MISSION_COLUMNS), mission_stats(rows))]


_PLANS: dict[str, Callable[[bool, int | None], Plan]] = {
    "cbf-qp": _cbf_plan, "refine": _refine_plan, "planner": _planner_plan, "ltl": _ltl_plan,
    "missions": _missions_plan}
_REPORTS: dict[str, Callable[[Sequence[Row]], list[str]]] = {
    "cbf-qp": _cbf_report, "refine": _refine_report, "planner": _planner_report, "ltl": _ltl_report,
    "missions": _missions_report}
_PACKAGES = ("numpy", "scipy", "casadi", "cvxpy", "clarabel", "osqp", "scs", "ecos", "proxsuite", "shapely",
             "networkx", "joblib", "dask", "distributed")


def run_suite(suite: str, out_dir: Path, *, quick: bool = False, jobs: int = 1, dask_address: str | None = None,
              rerun: bool = False, seeds: int | None = None, families: Sequence[str] | None = None,
              progress: bool = True) -> SuiteOutput:
    """Run one suite through the sweep engine and write its CSV and markdown report."""
    if suite not in _PLANS:
        raise SweepError(f"unknown benchmark suite {suite!r}; choose one of {list(SUITES)}")
    if seeds is not None and seeds < 1:
        raise SweepError(f"--seeds must be >= 1, got {seeds}")
    if families and suite != "missions":
        raise SweepError("--families applies to the missions suite only")
    plan = _missions_plan(quick, seeds, families) if suite == "missions" else _PLANS[suite](quick, seeds)
    stem = f"sweep_{suite.replace('-', '_')}" + ("_quick" if quick else "")
    out_dir = Path(out_dir)
    csv_path = out_dir / f"{stem}.csv"
    summary = run_sweep(plan.configs, plan.seeds, csv_path, jobs=jobs, dask_address=dask_address, rerun=rerun,
                        progress=progress)
    wanted = {(c.kind, c.config_id) for c in plan.configs}
    seed_set = {str(s) for s in plan.seeds}
    rows = [r for r in read_rows(csv_path) if (r["kind"], r["config_id"]) in wanted and r["seed"] in seed_set]
    errors = [r for r in rows if r["status"] != "ok"]
    header = run_header(_PACKAGES, {
        "mode": "quick" if quick else "full",
        "execution": f"Dask cluster {dask_address}" if dask_address else f"{jobs} local process(es)",
        "trials": f"{summary.total} ({summary.skipped} resumed from the CSV, {summary.failed} failed now)",
        "sweep wall time": f"{summary.wall_time:.1f} s"})
    blocks = [plan.note, *_REPORTS[suite](rows)]
    if errors:
        blocks.append(f"{len(errors)} trial(s) raised; first: {errors[0]['config_id']} seed {errors[0]['seed']}: "
                      f"{errors[0]['error'].splitlines()[0]}")
    blocks.append(f"CSV (one row per trial): `{csv_path.name}`")
    md = write_markdown(out_dir / f"{stem}.md", f"Benchmark sweep: {suite}", header, blocks)
    return SuiteOutput(csv=csv_path, markdown=md, sweep=summary)
