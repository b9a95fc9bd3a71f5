"""Exact solution for at most one barrier when no input bound binds (a test oracle)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from rip_opt.formulations.cbf_qp.checks import _brake_result, _result_from_solution
from rip_opt.formulations.cbf_qp.rows import _checked_inputs
from rip_opt.formulations.cbf_qp.spec import (
    CLOSED_FORM_SOLVER_NAME,
    CbfQpResult,
    CbfQpRows,
    CbfQpSpec,
    FilterStatus,
    _frozen,
    lookahead_jacobian,
)


def solve_single_barrier_closed_form(
    spec: CbfQpSpec, u_nom: Any, psi: Any, h: Any, grad_h: Any,
) -> CbfQpResult:
    """Exact solution of the filter QP with at most one barrier when no input bound binds.

    With ``a = ∇hᵀ J(ψ)``, ``b = −α h``: if ``aᵀu_nom ≥ b`` then ``u = u_nom``, ``s = 0``.  Otherwise
    the hard-constraint multiplier is ``λ = 2 (b − aᵀu_nom) / (aᵀW⁻¹a)``; if ``λ ≤ ρ`` then
    ``u = u_nom + (λ/2) W⁻¹a``, ``s = 0``, else the penalty caps it: ``u = u_nom + (ρ/2) W⁻¹a`` and
    ``s = b − aᵀu``.  (``a = 0`` leaves ``u = u_nom`` with ``s = max(0, b)``.)  This is the optimum of
    the problem without input bounds, hence of the bounded one whenever it satisfies the bounds; if
    it does not, or more than one barrier is given, the status is ``"not_applicable"``.
    """
    started = time.perf_counter()
    u0, psi_val, h_arr, g_arr = _checked_inputs(u_nom, psi, h, grad_h)
    k = h_arr.shape[0]
    A = g_arr @ lookahead_jacobian(psi_val, spec.lookahead)
    b = -spec.alpha * h_arr
    rows = CbfQpRows(A=A, b=b, u_nom=u0, barrier_values=_frozen(h_arr), kept_indices=np.arange(k), n_dropped=0)
    if k > 1:
        return _brake_result(rows, CLOSED_FORM_SOLVER_NAME, f"{k} barriers; the closed form handles at most one",
                             started, FilterStatus.NOT_APPLICABLE)
    inv_w = 1.0 / spec.weights
    u, slack = u0.copy(), 0.0
    if k == 1:
        a, b0 = A[0], float(b[0])
        deficit = b0 - float(a @ u0)
        curvature = float(a @ (inv_w * a))
        if deficit > 0.0:
            if curvature <= 0.0:
                slack = deficit
            else:
                multiplier = min(2.0 * deficit / curvature, spec.slack_penalty)
                u = u0 + 0.5 * multiplier * inv_w * a
                slack = max(b0 - float(a @ u), 0.0)
    if abs(u[0]) > spec.v_max or abs(u[1]) > spec.omega_max:
        return _brake_result(rows, CLOSED_FORM_SOLVER_NAME, "an input bound binds; the closed form ignores bounds",
                             started, FilterStatus.NOT_APPLICABLE)
    return _result_from_solution(spec, rows, u, slack, FilterStatus.OPTIMAL, CLOSED_FORM_SOLVER_NAME, started)
