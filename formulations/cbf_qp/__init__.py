"""CBF-QP safety filter for a unicycle through its look-ahead point (docs/concepts/reactive-control.md#safety-filter).

Layout.  :mod:`.spec` (specification, statuses, result), :mod:`.rows` (slot data), :mod:`.checks`
(the command check), one module per backend (:mod:`.daqp_fast`, :mod:`.clarabel_direct`,
:mod:`.cvxpy_reference`, :mod:`.closed_form`); :mod:`rip_opt.formulations.qp_solvers` is the registry
that owns the backend names.  Every name is importable from ``rip_opt.formulations.cbf_qp`` as before.

Model.  The robot state is ``(x, y, ψ)`` and its input ``u = (v, ω)``.  The look-ahead point
``p = (x, y) + d [cosψ, sinψ]`` moves with

    ṗ = J(ψ) u,        J(ψ) = [[cosψ, −d sinψ],
                               [sinψ,  d cosψ]],

which is invertible for ``d > 0``, so ``p`` is a fully actuated point.  The caller supplies, for each
barrier ``j``, its value ``h_j = sd_j(p) − (r + margin)`` (``sd_j`` the signed distance from ``p`` to
obstacle ``j``) and its gradient ``∇h_j`` at ``p``.  Choosing ``margin ≥ d`` makes ``h_j(p) ≥ 0`` imply
that the robot disk itself is clear, because ``‖(x, y) − p‖ = d``.

Quadratic programme (one shared slack ``s``, exact linear penalty):

    minimise_{u, s}   (u − u_nom)ᵀ W (u − u_nom) + ρ s
    subject to        ∇h_jᵀ J(ψ) u ≥ −α h_j − s     for every slot j = 1..n_slots
                      s ≥ 0,   |v| ≤ v_max,   |ω| ≤ ω_max,

with ``W = diag(weight_v, weight_omega)`` and ``ρ = slack_penalty``.  A single slack relaxes every
barrier by the same amount, so when the barriers conflict the filter minimises the worst violation.
The penalty is linear (an exact penalty): whenever the hard-constrained problem is feasible and the
sum of its Lagrange multipliers is at most ρ, the slack is exactly zero and the filter returns the
hard CBF-QP solution; the slack only becomes positive when no admissible input satisfies every
barrier.  The problem is always feasible (any bounded ``u`` with ``s`` large enough) and has a unique
``u`` (``W`` is positive definite), so every solver must return the same input.

Slot data.  The problem is built once with a fixed number of slots and cvxpy Parameters
``A`` (n_slots × 2, row j = ∇h_jᵀ J(ψ)), ``b`` (n_slots, ``b_j = −α h_j``) and ``u_nom``; it is DPP, so
cvxpy re-uses its canonicalisation between solves.  Unused slots hold the inactive row ``A_j = 0``,
``b_j = −1`` (``0 ≥ −1 − s``).  When more barriers than slots are given, the ``n_slots`` most critical
ones (smallest ``h_j``) are kept and a warning is logged.

Solvers.  :class:`CbfQpFastPath` (the controller's default) calls DAQP, a dual active-set solver for
small dense QPs, in two phases.  Phase 1 solves the hard problem in ``u`` alone,

    minimise (u − u_nom)ᵀ W (u − u_nom)   s.t.  A u ≥ b,  |v| ≤ v_max,  |ω| ≤ ω_max,

whose Hessian ``2W`` is positive definite, so the active-set answer is exact up to rounding.  If it is
feasible and its barrier multipliers satisfy ``Σ_j λ_j ≤ ρ``, then ``(u, s = 0)`` satisfies the KKT
conditions of the penalised problem (stationarity in ``s`` reads ``ρ − Σ_j λ_j − μ_s = 0`` with
``μ_s ≥ 0``), hence is its optimum.  Otherwise (infeasible, or multipliers above ρ) the slack is
positive and phase 2 solves the three-variable problem (singular Hessian: DAQP's proximal
iterations) and polishes the answer on the active set it reports by one exact KKT solve.  Any DAQP
failure, or an answer that fails the command check below, falls back to Clarabel
(:class:`CbfQpClarabel`: the same QP in Clarabel's standard form ``min ½xᵀPx + qᵀx, Gx + z = g,
z ≥ 0`` with ``x = (v, ω, s)`` written directly, fixed sparsity).  The fast path keeps one preallocated
workspace per row count (the rows, DAQP's bounds, ``J(ψ)``), tests the inputs' finiteness on the
margins ``A u − b`` it computes anyway (a row's margin is finite only if the row is; the itemised
checks run only to name a bad input), runs the command check below on plain floats and marks the
result ``command_checked``.  While its previous call was idle it tries the box projection of
``u_nom`` first (the optimum when it meets every row); after a call whose rows bound it calls DAQP
first.  :class:`CbfQpFilter` is the
reference formulation: one DPP cvxpy problem solved by any installed cvxpy solver that accepts it
(tests and benchmarks; cvxpy is imported only when it is built).
:func:`solve_single_barrier_closed_form` gives the exact solution for at most one barrier when the
input bounds do not bind.

Command check.  No answer is trusted because a solver says "solved": :func:`command_violation`
checks that ``u`` and ``s`` are finite, ``|v| ≤ v_max + τ``, ``|ω| ≤ ω_max + τ``, ``s ≥ −τ``,
``A_j u − b_j + s ≥ −τ`` for every kept barrier and that the objective is no worse than braking's
(``J(u, s) ≤ J(0, s₀) + τ (1 + |J(0, s₀)|)`` with ``s₀ = max(0, max_j b_j)``; this bounds the slack
a solver may claim), with ``τ = residual_tolerance``.  An answer that fails it is replaced by the
brake command and recorded with status :attr:`FilterStatus.REJECTED` and the reason.

Failure handling.  A solver that raises or ends with a non-optimal status never propagates: the
result carries status ``"solver_failed"``, the reason, and the brake command ``u = (0, 0)``
(``v = 0`` and ``ω = 0``; then ``ṗ = 0`` and ``ḣ_j = 0``, so a currently safe robot stays safe).
Bad options and bad inputs raise :class:`CbfQpSpecError`, :class:`CbfQpSolverNameError` and
:class:`CbfQpInputError` (all :class:`ValueError`).
"""

from __future__ import annotations

import daqp as daqp  # the fast path calls daqp.solve through this module (tests patch it here)

from rip_opt.formulations._qp_names import QpSolverNameError as QpSolverNameError
from rip_opt.formulations.cbf_qp.checks import (
    command_violation as command_violation,
)
from rip_opt.formulations.cbf_qp.clarabel_direct import (
    CbfQpClarabel as CbfQpClarabel,
)
from rip_opt.formulations.cbf_qp.closed_form import (
    solve_single_barrier_closed_form as solve_single_barrier_closed_form,
)
from rip_opt.formulations.cbf_qp.cvxpy_reference import CbfQpFilter as CbfQpFilter
from rip_opt.formulations.cbf_qp.cvxpy_reference import qp_capable_solvers as qp_capable_solvers
from rip_opt.formulations.cbf_qp.daqp_fast import (
    CbfQpFastPath as CbfQpFastPath,
)
from rip_opt.formulations.cbf_qp.rows import assemble_rows as assemble_rows
from rip_opt.formulations.cbf_qp.rows import barrier_rows as barrier_rows
from rip_opt.formulations.cbf_qp.spec import BRAKE_STATUSES as BRAKE_STATUSES
from rip_opt.formulations.cbf_qp.spec import CLARABEL_SETTINGS as CLARABEL_SETTINGS
from rip_opt.formulations.cbf_qp.spec import CLARABEL_SOLVER_NAME as CLARABEL_SOLVER_NAME
from rip_opt.formulations.cbf_qp.spec import CLOSED_FORM_SOLVER_NAME as CLOSED_FORM_SOLVER_NAME
from rip_opt.formulations.cbf_qp.spec import DAQP_SETTINGS as DAQP_SETTINGS
from rip_opt.formulations.cbf_qp.spec import FAST_PATH_SOLVER_NAME as FAST_PATH_SOLVER_NAME
from rip_opt.formulations.cbf_qp.spec import STATUS_NOT_APPLICABLE as STATUS_NOT_APPLICABLE
from rip_opt.formulations.cbf_qp.spec import STATUS_OPTIMAL as STATUS_OPTIMAL
from rip_opt.formulations.cbf_qp.spec import STATUS_OPTIMAL_INACCURATE as STATUS_OPTIMAL_INACCURATE
from rip_opt.formulations.cbf_qp.spec import STATUS_REJECTED as STATUS_REJECTED
from rip_opt.formulations.cbf_qp.spec import STATUS_SOLVER_FAILED as STATUS_SOLVER_FAILED
from rip_opt.formulations.cbf_qp.spec import SUCCESS_STATUSES as SUCCESS_STATUSES
from rip_opt.formulations.cbf_qp.spec import CbfQpError as CbfQpError
from rip_opt.formulations.cbf_qp.spec import CbfQpInputError as CbfQpInputError
from rip_opt.formulations.cbf_qp.spec import CbfQpResult as CbfQpResult
from rip_opt.formulations.cbf_qp.spec import CbfQpRows as CbfQpRows
from rip_opt.formulations.cbf_qp.spec import CbfQpSolverNameError as CbfQpSolverNameError
from rip_opt.formulations.cbf_qp.spec import CbfQpSpec as CbfQpSpec
from rip_opt.formulations.cbf_qp.spec import CbfQpSpecError as CbfQpSpecError
from rip_opt.formulations.cbf_qp.spec import FilterStatus as FilterStatus
from rip_opt.formulations.cbf_qp.spec import lookahead_jacobian as lookahead_jacobian

__all__ = [
    "BRAKE_STATUSES",
    "CLARABEL_SETTINGS",
    "CLARABEL_SOLVER_NAME",
    "CLOSED_FORM_SOLVER_NAME",
    "DAQP_SETTINGS",
    "FAST_PATH_SOLVER_NAME",
    "STATUS_NOT_APPLICABLE",
    "STATUS_OPTIMAL",
    "STATUS_OPTIMAL_INACCURATE",
    "STATUS_REJECTED",
    "STATUS_SOLVER_FAILED",
    "SUCCESS_STATUSES",
    "CbfQpClarabel",
    "CbfQpError",
    "CbfQpFastPath",
    "CbfQpFilter",
    "CbfQpInputError",
    "CbfQpResult",
    "CbfQpRows",
    "CbfQpSolverNameError",
    "CbfQpSpec",
    "CbfQpSpecError",
    "FilterStatus",
    "QpSolverNameError",
    "assemble_rows",
    "available_solvers",
    "barrier_rows",
    "command_violation",
    "lookahead_jacobian",
    "make_filter",
    "qp_capable_solvers",
    "solve_single_barrier_closed_form",
]
