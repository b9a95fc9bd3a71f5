"""CBF-QP safety filter solvers (docs/concepts/reactive-control.md#safety-filter, docs/concepts/missions.md#benchmarks):
``rip-opt bench cbf-qp``, benchmarks/bench_cbf_qp.py.

Seeded random filter problems (:mod:`rip_opt.sweep.cbf_instances`; 1, 4 and 12 barriers in a
12-slot filter, heading random, nominal input mostly forward, obstacles mostly ahead) are solved by

- ``cvxpy-<SOLVER>``: ``CbfQpFilter(spec, solver).solve`` for every installed cvxpy solver that
  accepts the QP (Clarabel with the module's tight tolerances, the others with cvxpy's defaults);
- ``fast-DAQP``: ``CbfQpFastPath.solve``, the controller's filter (DAQP in two phases, input checks,
  the command check, the result; Clarabel only as fallback);
- ``daqp-raw``: one ``daqp.solve`` call on matrices built before the timing: the fast path's first
  phase, the hard QP in ``u`` (what the fast path solves whenever the slack is zero);
- ``quadprog-raw``: ``quadprog.solve_qp`` on the same prebuilt hard QP (skipped when quadprog is
  not installed);
- ``direct-CLARABEL``: ``CbfQpClarabel.solve`` (the QP in Clarabel's standard form, the fallback);
- ``closed-form``: ``solve_single_barrier_closed_form`` on the one-barrier problems where no input
  bound binds (its statistics are over those problems only).

A raw method whose problem has a positive slack (the hard QP infeasible or its multipliers above ρ)
reports no time (its answer is not the filter's).

One trial (kind ``cbf_qp``) = one problem (seed) × one method: ``repeats`` timed calls after a
warm-up call on another problem (the first cvxpy solve canonicalises); its time is their median.
Per method and barrier count the report gives the success rate (status optimal or
optimal_inaccurate), the median time, the shifted geometric mean of time (shift 1e-4 s, failures
charged ``fail_time``) with its ratio to the best method of the same barrier count (qpbenchmark's
summary), and the largest deviation ``max |u − u_clarabel|`` from the cvxpy-Clarabel input.
Targets at 12 barriers: fast path median ≤ 15 µs and ≤ 2× the median of ``daqp-raw``.  Every trial
records ``box_feasible``: whether the box projection ``clip(u_nom)`` meets every barrier row.  Such an
idle problem the fast path answers without DAQP; every other one by DAQP's call plus its own input
checks, command check and result.  At 12 barriers nearly every problem binds, so the target is in
effect the DAQP-calling path's; the report also gives each path's median and its ratio to ``daqp-raw``
on the same problems (``daqp-raw`` calls DAQP on both).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.report import as_bool, as_float, markdown_table
from rip_opt.sweep.studies._base import (
    Row,
    Study,
    StudyOption,
    StudyPlan,
    StudyReport,
    StudySettings,
    median,
    median_time,
    ok_rows,
    solver_table,
    take,
    verdict,
)
from rip_opt.sweep.trial import Measured, TrialConfig

SHIFT_S = 1e-4
FAIL_TIME_S = 1.0
REFERENCE_METHOD = "cvxpy-CLARABEL"
FAST_METHOD = "fast-DAQP"
DAQP_RAW_METHOD = "daqp-raw"
QUADPROG_RAW_METHOD = "quadprog-raw"
CLARABEL_METHOD = "direct-CLARABEL"
CLOSED_METHOD = "closed-form"
TARGET_BARRIERS = 12
TARGET_FAST_MEDIAN_S = 15e-6
TARGET_RATIO_TO_RAW = 2.0


def _raw_hard_qp(method: str, spec: Any, rows: Any) -> Callable[[], Any]:
    """The hard QP in ``u`` (``min ½uᵀ(2W)u − (2W u_nom)ᵀu`` s.t. ``A u ≥ b``, box) for one raw solver call,
    every matrix built here, before the timing; the call returns an object with ``u`` and ``ok``."""
    n = rows.n_used
    A = np.ascontiguousarray(rows.A[:n])
    H = np.diag(2.0 * spec.weights)
    f = -2.0 * spec.weights * rows.u_nom
    if method == DAQP_RAW_METHOD:
        import daqp

        bu = np.concatenate([spec.input_bounds, np.full(n, 1e30)])
        bl = np.concatenate([-spec.input_bounds, rows.b[:n]])
        sense = np.zeros(n + 2, dtype=np.int32)

        def daqp_call() -> Any:
            x, _, flag, info = daqp.solve(H, f, A, bu, bl, sense, primal_tol=1e-12)
            return _Raw(np.asarray(x), flag == 1 and -float(info["lam"][2:].sum()) <= spec.slack_penalty,
                        int(info["iterations"]))

        return daqp_call
    import quadprog  # optional: the plan lists this method only when it imports

    C = np.vstack([A, np.eye(2), -np.eye(2)]).T  # quadprog: min ½xᵀGx − aᵀx s.t. Cᵀx ≥ b
    lower = np.concatenate([rows.b[:n], -spec.input_bounds, -spec.input_bounds])

    def quadprog_call() -> Any:
        try:
            x, _, _, iterations, lagrangian, _ = quadprog.solve_qp(H, -f, C, lower, 0)
        except ValueError:  # "constraints are inconsistent": the slack is positive
            return _Raw(np.zeros(2), False, -1)
        return _Raw(np.asarray(x), float(lagrangian[:n].sum()) <= spec.slack_penalty, int(iterations[0]))

    return quadprog_call


class _Raw:
    """A raw solver's answer in the shape of a filter result (``u``, ``ok``, zero slack)."""

    def __init__(self, u: np.ndarray, ok: bool, iterations: int) -> None:
        self.u, self.ok, self.iterations = u, ok, iterations
        self.slack, self.solver = 0.0, "raw"
        self.status = "optimal" if ok else "positive_slack"


def quadprog_installed() -> bool:
    """Whether the optional ``quadprog`` package imports."""
    try:
        import quadprog  # noqa: F401
    except ImportError:
        return False
    return True


def cbf_qp_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One seeded filter problem solved by one method (module docstring)."""
    from rip_opt.formulations import cbf_qp as cq
    from rip_opt.sweep.cbf_instances import cbf_instance, cbf_spec

    p = take(params, {"method", "n_barriers", "repeats"}, "cbf_qp")
    method, k = str(p["method"]), int(p["n_barriers"])
    spec = cbf_spec(max(k, 1))
    inst = cbf_instance(k, seed)
    warm = cbf_instance(k, seed + 1_000_003)
    solve: Callable[..., Any]
    if method in (DAQP_RAW_METHOD, QUADPROG_RAW_METHOD):
        rows = cq.assemble_rows(spec, inst.u_nom, inst.psi, inst.h, inst.grad_h)
        raw = _raw_hard_qp(method, spec, rows)
        solve = lambda *a: raw()  # noqa: E731
    elif method == FAST_METHOD:
        solve = cq.CbfQpFastPath(spec).solve
    elif method == CLARABEL_METHOD:
        solve = cq.CbfQpClarabel(spec).solve
    elif method == CLOSED_METHOD:
        if k != 1:
            raise SweepError("closed-form needs n_barriers = 1")
        solve = lambda *a: cq.solve_single_barrier_closed_form(spec, *a)  # noqa: E731
    elif method.startswith("cvxpy-"):
        name = method.removeprefix("cvxpy-")
        options: dict[str, Any] = {"output_flag": False} if name == "HIGHS" else {}
        solve = cq.CbfQpFilter(spec, solver=name, solver_options=options).solve
    else:
        raise SweepError(f"unknown CBF-QP method {method!r}; use cvxpy-<SOLVER>, {FAST_METHOD}, {CLARABEL_METHOD}, "
                         f"{DAQP_RAW_METHOD}, {QUADPROG_RAW_METHOD} or {CLOSED_METHOD}")
    solve(warm.u_nom, warm.psi, warm.h, warm.grad_h)  # canonicalisation / first call kept out of the timing
    result, med, fastest = median_time(lambda: solve(inst.u_nom, inst.psi, inst.h, inst.grad_h),
                                       int(p.get("repeats", 3)))
    rows = cq.assemble_rows(spec, inst.u_nom, inst.psi, inst.h, inst.grad_h)
    shortfall = rows.b[: rows.n_used] - rows.A[: rows.n_used] @ result.u
    box = np.clip(rows.u_nom, -spec.input_bounds, spec.input_bounds)
    box_feasible = bool(np.all(rows.A[: rows.n_used] @ box >= rows.b[: rows.n_used]))
    implied = float(max(0.0, shortfall.max())) if rows.n_used else 0.0
    deviation = result.u - rows.u_nom
    objective = float(deviation @ (spec.weights * deviation) + spec.slack_penalty * implied)
    return Measured(values={"method": method, "n_barriers": k, "solver": str(result.solver),
                            "solve_status": str(result.status), "success": bool(result.ok),
                            "v": float(result.u[0]), "omega": float(result.u[1]), "slack": float(result.slack),
                            "objective": objective if result.ok else math.nan,
                            "cbf_violation": max(0.0, implied - float(result.slack)),
                            "bound_violation": float(max(0.0, np.max(np.abs(result.u) - spec.input_bounds))),
                            "iterations": int(result.iterations), "box_feasible": box_feasible},
                    timings={"solve_median_s": med, "solve_min_s": fastest})


def plan(settings: StudySettings) -> StudyPlan:
    """Every capable cvxpy solver and the fast path at each barrier count, the closed form at one."""
    from rip_opt.formulations.cbf_qp import qp_capable_solvers
    from rip_opt.sweep.cbf_instances import cbf_spec

    counts = settings.int_list("barriers", (1, 4, 12))
    methods = [f"cvxpy-{name}" for name in qp_capable_solvers(cbf_spec(max(counts)))]
    methods += [FAST_METHOD, CLARABEL_METHOD, DAQP_RAW_METHOD]
    if quadprog_installed():
        methods.append(QUADPROG_RAW_METHOD)
    repeats = int(settings.option("repeats", 3 if settings.quick else 7))
    if repeats < 1:
        raise SweepError(f"--repeats must be >= 1, got {repeats}")
    configs = [TrialConfig.of("cbf_qp", f"{m}/k{k}", method=m, n_barriers=k, repeats=repeats)
               for k in counts for m in methods]
    if 1 in counts:
        configs.append(TrialConfig.of("cbf_qp", f"{CLOSED_METHOD}/k1", method=CLOSED_METHOD, n_barriers=1,
                                      repeats=repeats))
    seeds = settings.seed_range(3, 100)
    return StudyPlan.product(configs, seeds, f"{len(seeds)} problems per barrier count, median of {repeats} "
                             "calls each.")


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """Solver table per barrier count, deviation from cvxpy-Clarabel, the fast-path target."""
    fail_time = float(settings.option("fail_time", FAIL_TIME_S))
    ok = ok_rows(rows)
    reference = {(r["n_barriers"], r["seed"]): r for r in ok if r["method"] == REFERENCE_METHOD}
    groups: dict[str, dict[str, list[tuple[bool, float]]]] = {}
    deviation: dict[tuple[str, str], float] = {}
    for r in ok:
        if r["method"] == CLOSED_METHOD and r["solve_status"] == "not_applicable":
            continue
        if r["method"] in (DAQP_RAW_METHOD, QUADPROG_RAW_METHOD) and not as_bool(r["success"]):
            continue  # positive slack: the raw hard QP is not the filter's problem
        key = f"{r['n_barriers']} barriers"
        groups.setdefault(key, {}).setdefault(r["method"], []).append(
            (as_bool(r["success"]), as_float(r["wall_solve_median_s"])))
        ref = reference.get((r["n_barriers"], r["seed"]))
        if ref is not None and as_bool(r["success"]) and as_bool(ref["success"]):
            d = max(abs(as_float(r["v"]) - as_float(ref["v"])), abs(as_float(r["omega"]) - as_float(ref["omega"])))
            deviation[(key, r["method"])] = max(deviation.get((key, r["method"]), 0.0), d)
    table: list[list[object]] = []
    for group, method, n, success, med, sgm, ratio in solver_table(groups, SHIFT_S, fail_time):
        table.append([group, method, n, success, float(med) * 1e6, float(sgm) * 1e6, ratio,  # type: ignore[arg-type]
                      deviation.get((str(group), str(method)), math.nan)])
    blocks = [f"Shifted geometric mean with shift {SHIFT_S:g} s, failures charged {fail_time:g} s; ratio = sgm / "
              "best sgm of the same barrier count. Success = status optimal or optimal_inaccurate. closed-form: "
              "one-barrier problems where no input bound binds only.",
              markdown_table(["group", "method", "n", "success", "median (µs)", "sgm (µs)", "sgm ratio",
                              "max |u − u_clarabel|"], table)]

    def median_of(method: str, k: int | None = None, box_feasible: bool | None = None) -> float:
        return median(as_float(r["wall_solve_median_s"]) for r in ok if r["method"] == method
                      and (k is None or int(r["n_barriers"]) == k) and as_bool(r["success"])
                      and (box_feasible is None or as_bool(r.get("box_feasible", "")) == box_feasible))

    fast, raw = median_of(FAST_METHOD, TARGET_BARRIERS), median_of(DAQP_RAW_METHOD, TARGET_BARRIERS)
    ref_median = median_of(REFERENCE_METHOD)
    met = None
    if not math.isnan(fast):
        met = fast <= TARGET_FAST_MEDIAN_S and (math.isnan(raw) or fast <= TARGET_RATIO_TO_RAW * raw)
        blocks.append(f"Fast path median at {TARGET_BARRIERS} barriers: {fast * 1e6:.1f} µs (target ≤ "
                      f"{TARGET_FAST_MEDIAN_S * 1e6:.0f} µs), {fast / raw:.2f}× DAQP's raw call ({raw * 1e6:.1f} µs; "
                      f"target ≤ {TARGET_RATIO_TO_RAW:g}×): {verdict(met)}; quadprog raw "
                      f"{median_of(QUADPROG_RAW_METHOD, TARGET_BARRIERS) * 1e6:.1f} µs, direct Clarabel "
                      f"{median_of(CLARABEL_METHOD, TARGET_BARRIERS) * 1e6:.1f} µs, cvxpy-Clarabel median "
                      f"{ref_median * 1e6:.1f} µs over all problems.")
        blocks.append(_paths_line(ok, median_of))
    return StudyReport(tuple(blocks), met)


def _paths_line(ok: Sequence[Row], median_of: Callable[..., float]) -> str:
    """The fast path's median and its ratio to ``daqp-raw`` at the target barrier count, on the problems it
    answers by DAQP's call (box projection infeasible) and on the idle ones (box projection feasible)."""
    parts = []
    for label, feasible in (("DAQP-calling path (box projection infeasible)", False),
                            ("idle path (box projection feasible)", True)):
        n = sum(1 for r in ok if r["method"] == FAST_METHOD and int(r["n_barriers"]) == TARGET_BARRIERS
                and as_bool(r.get("box_feasible", "")) == feasible)
        fast = median_of(FAST_METHOD, TARGET_BARRIERS, feasible)
        raw = median_of(DAQP_RAW_METHOD, TARGET_BARRIERS, feasible)
        parts.append(f"{label}, {n} of the problems: fast path {fast * 1e6:.1f} µs, daqp-raw {raw * 1e6:.1f} µs, "
                     f"{fast / raw if raw > 0 else math.nan:.2f}×")
    return f"By path at {TARGET_BARRIERS} barriers: " + "; ".join(parts) + "."


STUDY = Study(
    name="cbf-qp", title="CBF-QP safety filter solvers", kinds={"cbf_qp": cbf_qp_trial}, plan=plan, report=report,
    packages=("numpy", "scipy", "cvxpy", "clarabel", "daqp", "quadprog", "osqp", "scs", "ecos", "proxsuite", "highspy"),
    options=(StudyOption("barriers", str, "comma-separated barrier counts (default 1,4,12)"),
             StudyOption("repeats", int, "timed calls per problem and method (default 3 quick, 7 full)"),
             StudyOption("fail_time", float, "seconds charged to a failed solve in the shifted geometric mean")),
)
