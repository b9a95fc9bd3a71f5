"""The command check every answer passes before use, and the results built from an answer or a brake."""

from __future__ import annotations

import logging
import math
import time
from typing import Any

import numpy as np

from rip_opt.formulations.cbf_qp.rows import _INF
from rip_opt.formulations.cbf_qp.spec import CbfQpResult, CbfQpRows, CbfQpSpec, FilterStatus, _frozen

logger = logging.getLogger(__name__)


def command_violation(spec: CbfQpSpec, A: np.ndarray, b: np.ndarray, u_nom: np.ndarray, u: np.ndarray,
                      slack: float) -> str:
    """Why ``(u, s)`` must not be applied, or ``""`` when it passes the command check.

    With ``τ = spec.residual_tolerance``: ``u``, ``s`` finite; ``|v| ≤ v_max + τ``, ``|ω| ≤ ω_max + τ``;
    ``s ≥ −τ``; ``A_j u − b_j + s ≥ −τ`` for every row; and ``J(u, s) ≤ J(0, s₀) + τ (1 + |J(0, s₀)|)``
    where ``J(u, s) = (u − u_nom)ᵀ W (u − u_nom) + ρ s`` and ``s₀ = max(0, max_j b_j)`` (braking is
    always admissible, so no optimum is worse; this bounds the slack an answer may claim).
    """
    u_arr = np.asarray(u, dtype=float).reshape(-1)
    if u_arr.shape != (2,):
        return f"command of shape {u_arr.shape} instead of (v, omega)"
    b_arr = np.asarray(b, dtype=float).reshape(-1)
    with np.errstate(invalid="ignore", over="ignore"):
        margins = np.asarray(A, dtype=float).reshape(-1, 2) @ u_arr - b_arr
    worst = _worst_margin(margins.tolist())
    v0, w0 = (float(x) for x in np.asarray(u_nom, dtype=float).reshape(-1)[:2])
    return _violation(spec, float(u_arr[0]), float(u_arr[1]), float(slack), worst, b_arr, v0, w0)[0]


def _worst_margin(margins: list[float]) -> float:
    """``min_j margins_j`` (``inf`` without rows, ``nan`` if any margin is nan)."""
    if not margins:
        return math.inf
    worst = min(margins)
    if math.isnan(sum(margins)):  # min() may step over a nan; a nan margin must fail the check
        return math.nan
    return worst


def _violation(spec: CbfQpSpec, v: float, w: float, s: float, worst_margin: float, b: np.ndarray,
               v0: float, w0: float) -> tuple[str, float]:
    """:func:`command_violation` given ``worst_margin = min_j (A u − b)_j`` (``inf`` without rows) and
    ``u_nom = (v0, w0)``; also returns ``worst_margin + s``.  Plain float arithmetic (the filter's hot
    path); ``b`` is read only when the objective exceeds braking's without slack."""
    tol = spec.residual_tolerance
    worst = _INF
    # v + w + s is not finite when any of them is not (or when huge ones overflow: then test each).
    if not math.isfinite(v + w + s) and not (math.isfinite(v) and math.isfinite(w) and math.isfinite(s)):
        return f"non-finite command (v, omega, s) = ({v!r}, {w!r}, {s!r})", worst
    if abs(v) > spec.v_max + tol or abs(w) > spec.omega_max + tol:
        return (f"command (v, omega) = ({v:.6g}, {w:.6g}) outside the input bounds "
                f"|v| <= {spec.v_max:g}, |omega| <= {spec.omega_max:g}"), worst
    if s < -tol:
        return f"negative slack {s:.6g}", worst
    if worst_margin != _INF:
        worst = worst_margin + s
        if not worst >= -tol:
            return f"a barrier row is violated by {-worst:.3g} (A u - b + s >= 0 required)", worst
    wv, ww = spec.weight_v, spec.weight_omega
    dv, dw = v - v0, w - w0
    cost = wv * dv * dv + ww * dw * dw + (spec.slack_penalty * s if s > 0.0 else 0.0)
    brake_cost = wv * v0 * v0 + ww * w0 * w0
    if cost > brake_cost + tol * (1.0 + brake_cost) and b.shape[0]:  # s₀ > 0 only raises braking's cost
        brake_cost += spec.slack_penalty * max(0.0, float(b.max()))
    if cost > brake_cost + tol * (1.0 + abs(brake_cost)):
        return f"objective {cost:.6g} is worse than braking's {brake_cost:.6g}", worst
    return "", worst


def _result_from_solution(
    spec: CbfQpSpec, rows: CbfQpRows, u: np.ndarray, slack: float, status: FilterStatus, solver: str,
    started: float, iterations: int = -1, reason: str = "",
) -> CbfQpResult:
    """The result for a solver's answer: checked by :func:`command_violation` (rejected → brake)."""
    n = rows.n_used
    violation = command_violation(spec, rows.A[:n], rows.b[:n], rows.u_nom, u, slack)
    if violation:
        return _brake_result(rows, solver, violation, started, FilterStatus.REJECTED)
    margins = rows.A[:n].dot(u) - rows.b[:n]
    tol = spec.active_tolerance
    changed = bool(np.max(np.abs(u - rows.u_nom)) > tol)
    binding = bool(n > 0 and np.min(margins + slack) <= tol)
    return CbfQpResult(
        status=status, u=_frozen(u), slack=float(max(slack, 0.0)), active=changed or binding,
        solve_time=time.perf_counter() - started, solver=solver, barrier_values=rows.barrier_values,
        cbf_margins=_frozen(margins), n_dropped=rows.n_dropped, iterations=iterations, reason=reason,
        command_checked=rows.n_dropped == 0,
    )


def _brake_result(rows: CbfQpRows, solver: str, reason: str, started: float,
                  status: FilterStatus = FilterStatus.SOLVER_FAILED) -> CbfQpResult:
    n = rows.n_used
    level = logging.DEBUG if status == FilterStatus.NOT_APPLICABLE else logging.WARNING
    logger.log(level, "CBF-QP %s (%s): %s; returning v = 0, omega = 0", status.value, solver, reason)
    return CbfQpResult(
        status=status, u=_frozen(np.zeros(2)), slack=0.0, active=True,
        solve_time=time.perf_counter() - started, solver=solver, barrier_values=rows.barrier_values,
        cbf_margins=_frozen(-rows.b[:n]), reason=reason, n_dropped=rows.n_dropped,
    )


def _usable_solution(u: Any, slack: Any) -> tuple[np.ndarray, float] | None:
    if u is None or slack is None:
        return None
    u_arr = np.asarray(u, dtype=float).reshape(-1)
    slack_val = float(np.asarray(slack, dtype=float).reshape(-1)[0])
    if u_arr.shape != (2,) or not (np.all(np.isfinite(u_arr)) and math.isfinite(slack_val)):
        return None
    return u_arr, slack_val
