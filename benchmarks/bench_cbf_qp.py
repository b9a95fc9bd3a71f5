"""Benchmark of the CBF-QP safety filter's solvers (DESIGN §7, §11).

The same seeded random filter problems (1, 4 and 12 barriers in a 12-slot filter, robot heading
random, nominal input mostly forward, obstacles mostly ahead) are solved by

- ``cvxpy-<SOLVER>``: ``CbfQpFilter(spec, solver).solve`` for every installed cvxpy solver that
  accepts the QP (Clarabel with the module's tight tolerances, the others with cvxpy's defaults);
- ``fast-CLARABEL``: ``CbfQpFastPath.solve`` (Clarabel called directly, no cvxpy at solve time);
- ``closed-form``: ``solve_single_barrier_closed_form`` on the one-barrier instances where no input
  bound binds (its statistics are over those instances only).

Each call is timed ``--repeats`` times (wall clock, whole call including input checks); an instance's
time is the median of its repeats.  Per method and barrier count the table gives the success rate
(solver status optimal or optimal_inaccurate), the median time, the shifted geometric mean of time
(qpbenchmark's summary; shift 1e-4 s because these solves take 1e-5 … 1e-2 s, failures counted at
``--fail-time``) with its ratio to the best method of the same barrier count, and the largest
deviation ``max |u − u_clarabel|`` from the cvxpy-Clarabel input.  Output: a long-format CSV and a
markdown table in benchmarks/results/.  Target: fast path median ≤ 0.25 ms per solve.

    python benchmarks/bench_cbf_qp.py [--quick] [--instances N] [--repeats R] [--seed S] [--out-dir D]
"""

from __future__ import annotations

import argparse
import functools
import logging
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import (  # benchmarks/ is put on sys.path above
    RESULTS_DIR,
    markdown_table,
    run_header,
    shifted_geometric_mean,
    write_csv,
    write_markdown,
)
from rip_opt.formulations.cbf_qp import (
    CLARABEL_SETTINGS,
    CbfQpFastPath,
    CbfQpFilter,
    CbfQpResult,
    CbfQpSpec,
    assemble_rows,
    qp_capable_solvers,
    solve_single_barrier_closed_form,
)

from rip_opt.params.controller import ControllerParams
from rip_opt.sweep.cbf_instances import OMEGA_MAX, V_MAX, CbfInstance, cbf_instance

CSV_COLUMNS = (
    "n_barriers", "instance", "method", "solver", "status", "success", "time_median_s", "time_min_s",
    "repeats", "v", "omega", "slack", "objective", "deviation_vs_clarabel", "bound_violation",
    "cbf_violation", "iterations",
)
REFERENCE_METHOD = "cvxpy-CLARABEL"
FAST_METHOD = "fast-CLARABEL"
CLOSED_METHOD = "closed-form"
TARGET_FAST_MEDIAN_S = 0.25e-3
SHIFT_S = 1e-4


Instance = CbfInstance


def make_instances(n_instances: int, n_barriers: int, seed: int) -> list[Instance]:
    """Seeded filter problems with obstacles mostly ahead of the robot (the sweep engine's generator,
    :func:`rip_opt.sweep.cbf_instances.cbf_instance`, so both benchmarks solve the same problems)."""
    return [cbf_instance(n_barriers, seed * 100_003 + k) for k in range(n_instances)]


def _objective(spec: CbfQpSpec, instance: Instance, u: np.ndarray) -> tuple[float, float, float]:
    """Objective of ``u`` with the least slack that makes it feasible, that slack, the bound violation."""
    rows = assemble_rows(spec, instance.u_nom, instance.psi, instance.h, instance.grad_h)
    shortfall = rows.b[: rows.n_used] - rows.A[: rows.n_used] @ u
    slack = float(max(0.0, shortfall.max())) if rows.n_used else 0.0
    deviation = u - rows.u_nom
    objective = float(deviation @ (spec.weights * deviation) + spec.slack_penalty * slack)
    bound_violation = float(max(0.0, np.max(np.abs(u) - spec.input_bounds)))
    return objective, slack, bound_violation


def _time_calls(call: Callable[[], CbfQpResult], repeats: int) -> tuple[CbfQpResult, list[float]]:
    times, result = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - started)
    assert result is not None
    return result, times


def build_methods(spec: CbfQpSpec) -> dict[str, Callable[[Instance], CbfQpResult]]:
    """The solve paths keyed by method name (cvxpy path per capable installed solver, fast path)."""
    methods: dict[str, Callable[[Instance], CbfQpResult]] = {}
    for name in qp_capable_solvers(spec):
        options: dict[str, Any] = {"output_flag": False} if name == "HIGHS" else {}
        filt = CbfQpFilter(spec, solver=name, solver_options=options)
        methods[f"cvxpy-{name}"] = _caller(filt.solve)
    methods[FAST_METHOD] = _caller(CbfQpFastPath(spec).solve)
    return methods


def _caller(solve: Callable[[Any, Any, Any, Any], CbfQpResult]) -> Callable[[Instance], CbfQpResult]:
    def call(inst: Instance) -> CbfQpResult:
        return solve(inst.u_nom, inst.psi, inst.h, inst.grad_h)

    return call


def run(instances_per_count: int, repeats: int, seed: int, barrier_counts: Sequence[int],
        spec: CbfQpSpec) -> list[dict[str, Any]]:
    """Solve every instance with every method; return long-format rows."""
    methods = build_methods(spec)
    warm = make_instances(1, 1, seed + 1)[0]

    def closed_form(inst: Instance) -> CbfQpResult:
        return solve_single_barrier_closed_form(spec, inst.u_nom, inst.psi, inst.h, inst.grad_h)

    for method in methods.values():  # first cvxpy solve canonicalises the problem: keep it out
        method(warm)
    rows: list[dict[str, Any]] = []
    for k in barrier_counts:
        for index, instance in enumerate(make_instances(instances_per_count, k, seed)):
            calls = dict(methods)
            if k == 1:
                calls[CLOSED_METHOD] = closed_form
            results = {}
            for name, method in calls.items():
                result, times = _time_calls(functools.partial(method, instance), repeats)
                results[name] = (result, times)
            reference = results[REFERENCE_METHOD][0]
            for name, (result, times) in results.items():
                success = result.ok
                objective, implied_slack, bound_violation = _objective(spec, instance, result.u)
                deviation = (float(np.max(np.abs(result.u - reference.u)))
                             if success and reference.ok else math.nan)
                rows.append({
                    "n_barriers": k, "instance": index, "method": name, "solver": result.solver,
                    "status": result.status, "success": int(success),
                    "time_median_s": float(np.median(times)), "time_min_s": float(np.min(times)),
                    "repeats": repeats, "v": float(result.u[0]), "omega": float(result.u[1]),
                    "slack": result.slack, "objective": objective if success else math.nan,
                    "deviation_vs_clarabel": deviation, "bound_violation": bound_violation,
                    "cbf_violation": max(0.0, implied_slack - result.slack) if success else math.nan,
                    "iterations": result.iterations,
                })
    return rows


def summarise(rows: Sequence[dict[str, Any]], fail_time: float) -> list[list[Any]]:
    """Table rows: per barrier count and method, success, median and shifted geometric mean times."""
    table: list[list[Any]] = []
    for k in sorted({row["n_barriers"] for row in rows}):
        group = [row for row in rows if row["n_barriers"] == k]
        stats = {}
        for method in dict.fromkeys(row["method"] for row in group):
            mine = [row for row in group if row["method"] == method]
            if method == CLOSED_METHOD:
                mine = [row for row in mine if row["status"] != "not_applicable"]
                if not mine:
                    continue
            times = np.array([row["time_median_s"] if row["success"] else fail_time for row in mine])
            deviations = [row["deviation_vs_clarabel"] for row in mine
                          if not math.isnan(row["deviation_vs_clarabel"])]
            stats[method] = {
                "n": len(mine),
                "success": float(np.mean([row["success"] for row in mine])),
                "median": float(np.median([row["time_median_s"] for row in mine])),
                "sgm": shifted_geometric_mean(times, SHIFT_S),
                "max_dev": max(deviations) if deviations else math.nan,
            }
        best = min(item["sgm"] for item in stats.values())
        for method, item in stats.items():
            table.append([k, method, item["n"], f"{100 * item['success']:.0f} %", item["median"] * 1e6,
                          item["sgm"] * 1e6, item["sgm"] / best, item["max_dev"]])
    return table


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a few instances, finishes in seconds")
    parser.add_argument("--instances", type=int, default=None, help="instances per barrier count")
    parser.add_argument("--repeats", type=int, default=None, help="timed calls per instance and method")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--barriers", type=str, default="1,4,12", help="comma-separated barrier counts")
    parser.add_argument("--fail-time", type=float, default=1.0,
                        help="seconds charged to a failed solve in the shifted geometric mean")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    instances = args.instances or (6 if args.quick else 100)
    repeats = args.repeats or (3 if args.quick else 7)
    counts = [int(part) for part in args.barriers.split(",") if part.strip()]
    if instances < 1 or repeats < 1 or not counts or min(counts) < 0:
        parser.error("--instances and --repeats must be >= 1 and --barriers non-negative integers")
    logging.disable(logging.WARNING)  # solver failures are counted in the table, not logged per call

    defaults = ControllerParams()
    spec = CbfQpSpec(n_slots=max(defaults.n_slots, max(counts)), v_max=V_MAX, omega_max=OMEGA_MAX,
                     lookahead=defaults.lookahead, alpha=defaults.alpha,
                     slack_penalty=defaults.slack_penalty)
    rows = run(instances, repeats, args.seed, counts, spec)
    table = summarise(rows, args.fail_time)

    stem = "cbf_qp_quick" if args.quick else "cbf_qp"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    fast_median = float(np.median([row["time_median_s"] for row in rows if row["method"] == FAST_METHOD]))
    ref_median = float(np.median([row["time_median_s"] for row in rows if row["method"] == REFERENCE_METHOD]))
    verdict = "met" if fast_median <= TARGET_FAST_MEDIAN_S else "NOT met"
    header = run_header(("numpy", "scipy", "cvxpy", "clarabel", "osqp", "scs", "highspy"))
    body = [
        f"Spec: {spec}. Clarabel settings: {dict(CLARABEL_SETTINGS)}. {instances} instances per barrier "
        f"count, {repeats} timed calls each (median), seed {args.seed}. Shifted geometric mean with shift "
        f"{SHIFT_S:g} s, failures charged {args.fail_time:g} s; ratio = sgm / best sgm of the same "
        "barrier count. Success = status optimal or optimal_inaccurate. closed-form: only instances "
        "with one barrier and no binding input bound.",
        markdown_table(["barriers", "method", "n", "success", "median (µs)", "sgm (µs)", "sgm ratio",
                        "max |u − u_clarabel|"], table),
        f"Fast path median over all instances: {fast_median * 1e6:.1f} µs (target ≤ "
        f"{TARGET_FAST_MEDIAN_S * 1e6:.0f} µs: {verdict}); cvxpy-Clarabel median {ref_median * 1e6:.1f} µs, "
        f"ratio {ref_median / fast_median:.1f}×.",
    ]
    md_path = write_markdown(args.out_dir / f"{stem}.md", "CBF-QP safety filter solvers", header, body)
    sys.stdout.write(md_path.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
