"""CBF-QP safety filter for a unicycle through its look-ahead point (DESIGN §7).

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

import enum
import itertools
import logging
import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Final

import daqp
import numpy as np

from rip_opt.formulations._validation import finite_array, frozen_copy, integer, positive
from rip_opt.formulations.errors import RipOptError

if TYPE_CHECKING:  # cvxpy is imported only when the reference formulation is built
    import cvxpy as cp

logger = logging.getLogger(__name__)


class FilterStatus(str, enum.Enum):
    """Outcome of one filter call (compares equal to its string value).

    ``OPTIMAL`` / ``OPTIMAL_INACCURATE``: the solver's answer passed the command check and is applied;
    ``SOLVER_FAILED``: the solver raised, ended with a non-optimal status or returned no finite answer
    (brake); ``REJECTED``: the solver claimed success but the command failed :func:`command_violation`
    (brake); ``NOT_APPLICABLE``: the closed form cannot solve this instance (brake); ``OFF``: the
    controller's filter is disabled (the nominal input is applied).
    """

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    SOLVER_FAILED = "solver_failed"
    REJECTED = "rejected"
    NOT_APPLICABLE = "not_applicable"
    OFF = "off"

    def __str__(self) -> str:
        return str(self.value)


STATUS_OPTIMAL: Final = FilterStatus.OPTIMAL
STATUS_OPTIMAL_INACCURATE: Final = FilterStatus.OPTIMAL_INACCURATE
STATUS_SOLVER_FAILED: Final = FilterStatus.SOLVER_FAILED
STATUS_REJECTED: Final = FilterStatus.REJECTED
STATUS_NOT_APPLICABLE: Final = FilterStatus.NOT_APPLICABLE
SUCCESS_STATUSES: Final = frozenset({FilterStatus.OPTIMAL, FilterStatus.OPTIMAL_INACCURATE})
BRAKE_STATUSES: Final = frozenset({FilterStatus.SOLVER_FAILED, FilterStatus.REJECTED, FilterStatus.NOT_APPLICABLE})

FAST_PATH_SOLVER_NAME: Final = "DAQP"
CLARABEL_SOLVER_NAME: Final = "CLARABEL-direct"
CLOSED_FORM_SOLVER_NAME: Final = "closed-form"

_INACTIVE_ROW_RHS: Final = -1.0
_DAQP_INF: Final = 1e30
DAQP_SETTINGS: Final[Mapping[str, float]] = {"primal_tol": 1e-12}
"""DAQP settings of the fast path: DAQP's default primal tolerance (1e-6) lets an inactive barrier be
violated by up to that much before it enters the active set; 1e-12 keeps the answer exact."""

CLARABEL_SETTINGS: Final[Mapping[str, float]] = {
    "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-9,
}
"""Clarabel tolerances used by both the cvxpy path and the direct Clarabel path.

Clarabel's defaults (1e-8) leave ``u`` up to ~1e-5 off the optimum on nearly degenerate instances
(a bound or barrier that barely binds, a weak weight); these cost about two more interior-point
iterations and put ``u`` within ~1e-8 of an exact active-set solution.  Stalled runs still end as
``AlmostSolved`` (Clarabel's reduced tolerances), reported as ``"optimal_inaccurate"``.
"""


class CbfQpError(RipOptError, ValueError):
    """Base class of the CBF-QP filter's errors about bad options or inputs."""


class CbfQpSpecError(CbfQpError):
    """A :class:`CbfQpSpec` field is out of range; the message names the field and the valid range."""


class CbfQpSolverNameError(CbfQpError):
    """The requested solver is not installed or cannot solve this QP; the message lists usable ones."""


class CbfQpInputError(CbfQpError):
    """An argument of ``solve`` has the wrong shape or is not finite; the message says which."""


@dataclass(frozen=True)
class CbfQpSpec:
    """Shape and constants of the CBF-QP filter.

    ``n_slots`` constraint slots; input bounds ``|v| ≤ v_max`` (m/s), ``|ω| ≤ omega_max`` (rad/s);
    look-ahead offset ``lookahead = d`` (m, > 0); class-K gain ``alpha`` (1/s) of ``ḣ ≥ −α h``;
    ``slack_penalty = ρ`` of the exact penalty ``ρ s``; weights of ``W = diag(weight_v, weight_omega)``
    (the default makes a turn ten times cheaper than the same change of speed, so the filter steers
    round an obstacle rather than stopping when both work).  ``active_tolerance`` decides when the
    result counts as "active": the input moved by more than it (∞-norm) or a barrier row is within it
    of binding.  Interior-point solvers return an unconstrained optimum only to about 1e-10 … 1e-9, so
    the default 1e-7 keeps solver noise from flagging an idle filter.  ``residual_tolerance = τ`` is
    the slack the command check (:func:`command_violation`) allows on bounds and barrier rows.
    """

    n_slots: int
    v_max: float
    omega_max: float
    lookahead: float
    alpha: float
    slack_penalty: float
    weight_v: float = 1.0
    weight_omega: float = 0.1
    active_tolerance: float = 1e-7
    residual_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        integer(self.n_slots, "n_slots", CbfQpSpecError, 1)
        for name in ("v_max", "omega_max", "lookahead", "alpha", "slack_penalty", "weight_v",
                     "weight_omega", "active_tolerance", "residual_tolerance"):
            positive(getattr(self, name), name, CbfQpSpecError)

    @property
    def weights(self) -> np.ndarray:
        """Diagonal of ``W`` as ``(weight_v, weight_omega)``."""
        return np.array([self.weight_v, self.weight_omega], dtype=float)

    @property
    def input_bounds(self) -> np.ndarray:
        """``(v_max, omega_max)``."""
        return np.array([self.v_max, self.omega_max], dtype=float)


def lookahead_jacobian(psi: float, lookahead: float) -> np.ndarray:
    """``J(ψ) = [[cosψ, −d sinψ], [sinψ, d cosψ]]`` so that ``ṗ = J(ψ) (v, ω)``."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -lookahead * s], [s, lookahead * c]])


@dataclass(frozen=True)
class CbfQpRows:
    """Slot data of one filter problem: ``A u ≥ b − s`` row by row, plus what produced it.

    ``A`` (n_slots × 2) and ``b`` (n_slots) include the inactive rows of unused slots; ``n_used``
    rows at the top are real barriers.  ``barrier_values`` are the kept ``h_j`` (same order as the
    rows), ``kept_indices`` their positions in the caller's arrays, ``n_dropped`` how many barriers
    did not fit into the slots.
    """

    A: np.ndarray
    b: np.ndarray
    u_nom: np.ndarray
    barrier_values: np.ndarray
    kept_indices: np.ndarray
    n_dropped: int

    @property
    def n_used(self) -> int:
        return int(self.barrier_values.shape[0])


_frozen = frozen_copy
_REAL_TYPES: Final = (float, int, np.floating, np.integer)
_perf_counter: Final = time.perf_counter
_INF: Final = math.inf


def _checked_inputs(u_nom: Any, psi: Any, h: Any, grad_h: Any) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """``(u_nom (2,), ψ, h (k,), ∇h (k, 2))`` as float arrays; :class:`CbfQpInputError` naming the bad one.

    Fast when the inputs are well formed (one finiteness test of their sum); the itemised checks run
    only when that test or a shape test fails, to say which argument is wrong.
    """
    try:
        u_arr = np.asarray(u_nom, dtype=float)
        h_arr = np.asarray(h, dtype=float)
        g_arr = np.asarray(grad_h, dtype=float)
        psi_val = float(psi) if isinstance(psi, _REAL_TYPES) else math.nan
    except (TypeError, ValueError):
        psi_val = math.nan
    else:
        if (u_arr.shape == (2,) and h_arr.ndim == 1 and g_arr.shape == (h_arr.shape[0], 2)
                and math.isfinite(psi_val + float(u_arr.sum()) + float(h_arr.sum()) + float(g_arr.sum()))):
            return u_arr, psi_val, h_arr, g_arr
    u_arr = finite_array(u_nom, "u_nom", (2,), CbfQpInputError)
    psi_val = float(finite_array(psi, "psi", (), CbfQpInputError, hint="a scalar"))
    h_arr = finite_array(h, "h", (None,), CbfQpInputError)
    g_arr = finite_array(grad_h, "grad_h", (h_arr.shape[0], 2), CbfQpInputError)
    return u_arr, psi_val, h_arr, g_arr


def _require_finite(A: np.ndarray, b: np.ndarray, inputs: tuple[Any, ...]) -> None:
    """Raise :class:`CbfQpInputError` naming the bad argument of ``inputs = (u_nom, psi, h, grad_h)`` when
    the rows ``A``, ``b`` built from them are not finite (an overflow of finite inputs passes)."""
    if not math.isfinite(float(A.sum()) + float(b.sum())):
        _checked_inputs(*inputs)


def _most_critical(spec: CbfQpSpec, h_arr: np.ndarray) -> np.ndarray:
    """Indices of the ``n_slots`` smallest ``h`` (in their original order); logs what is dropped."""
    kept = np.sort(np.argsort(h_arr, kind="stable")[: spec.n_slots])
    logger.warning(
        "%d barriers given for %d slots: keeping the %d most critical (smallest h), dropping %d "
        "with h >= %.4g; raise n_slots to keep them all",
        h_arr.shape[0], spec.n_slots, spec.n_slots, h_arr.shape[0] - spec.n_slots,
        float(np.min(np.delete(h_arr, kept))),
    )
    return kept


def _checked_offsets(offsets: Any, k: int) -> np.ndarray | None:
    """Per-row look-ahead offsets ``(k,)`` (finite, > 0), or None for the spec's own."""
    if offsets is None:
        return None
    arr = finite_array(offsets, "offsets", (k,), CbfQpInputError)
    if np.any(arr <= 0.0):
        raise CbfQpInputError(f"offsets must be positive look-ahead distances, got {arr!r}")
    return arr


def barrier_rows(grad: np.ndarray, psi: float, lookahead: float, offsets: np.ndarray | None = None) -> np.ndarray:
    """``A_j = ∇h_jᵀ J(ψ, d_j)`` for every row: ``d_j = lookahead``, or ``offsets[j]`` when given.

    A barrier evaluated at the point ``x + d_j [cosψ, sinψ]`` (rigidly ahead of the robot, e.g. the
    centre of a carried object) moves with ``J(ψ, d_j)``, so rows of different look-ahead points mix
    in one QP: ``A_j = (∇h_j·e, d_j ∇h_j·e⊥)`` with ``e = (cosψ, sinψ)``, ``e⊥ = (−sinψ, cosψ)``.
    """
    if offsets is None:
        return grad @ lookahead_jacobian(psi, lookahead)
    c, s = math.cos(psi), math.sin(psi)
    A = np.empty((grad.shape[0], 2))
    A[:, 0] = grad[:, 0] * c + grad[:, 1] * s
    A[:, 1] = offsets * (grad[:, 1] * c - grad[:, 0] * s)
    return A


def assemble_rows(spec: CbfQpSpec, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpRows:
    """Validate the inputs and fill the slots: ``A_j = ∇h_jᵀ J(ψ)``, ``b_j = −α h_j``.

    ``u_nom`` has shape (2,), ``psi`` is a finite scalar, ``h`` shape (k,), ``grad_h`` shape (k, 2);
    ``offsets`` (k,): each row's own look-ahead distance (:func:`barrier_rows`; default the spec's).
    With ``k > n_slots`` the ``n_slots`` barriers of smallest ``h`` are kept (a warning is logged).
    """
    u_nom_arr, psi_val, h_arr, grad_arr = _checked_inputs(u_nom, psi, h, grad_h)
    k = h_arr.shape[0]
    off = _checked_offsets(offsets, k)
    kept = _most_critical(spec, h_arr) if k > spec.n_slots else np.arange(k)
    A = np.zeros((spec.n_slots, 2))
    b = np.full(spec.n_slots, _INACTIVE_ROW_RHS)
    n_used = kept.shape[0]
    A[:n_used] = barrier_rows(grad_arr[kept], psi_val, spec.lookahead, None if off is None else off[kept])
    b[:n_used] = -spec.alpha * h_arr[kept]
    return CbfQpRows(A=A, b=b, u_nom=u_nom_arr, barrier_values=_frozen(h_arr[kept]),
                     kept_indices=kept, n_dropped=int(k - n_used))


@dataclass(frozen=True)
class CbfQpResult:
    """Outcome of one filter solve.

    ``status`` a :class:`FilterStatus`: ``"optimal"``, ``"optimal_inaccurate"``, ``"solver_failed"``
    or ``"rejected"`` (then ``u`` is the brake command (0, 0), ``slack`` 0 and ``reason`` says why)
    or, for the closed form only, ``"not_applicable"`` (more than one barrier or a binding input bound;
    ``u`` is then (0, 0) too).  ``u = (v, ω)``; ``slack`` the shared slack ``s``; ``active`` whether
    the input changed or a barrier binds (see :attr:`CbfQpSpec.active_tolerance`); ``solve_time``
    wall-clock seconds of the whole call; ``solver`` the solver whose answer was used; ``barrier_values``
    the kept ``h_j``; ``cbf_margins`` the achieved ``∇h_jᵀ J u + α h_j`` of the kept barriers
    (≥ −slack up to solver accuracy); ``n_dropped`` barriers that did not fit into the slots;
    ``iterations`` when the solver reports it; ``reason`` why the result is a brake or why the fast
    path fell back to Clarabel; ``command_checked`` True only when this module's command check
    (:func:`command_violation`, or the fast path's same check on its own rows) passed ``u`` against
    every barrier the caller gave (none dropped) — set by this module's solvers, never by default, so
    a caller may skip its own check of such a result (the controller does, for its own filters).
    """

    status: FilterStatus
    u: np.ndarray
    slack: float
    active: bool
    solve_time: float
    solver: str
    barrier_values: np.ndarray
    cbf_margins: np.ndarray
    reason: str = ""
    n_dropped: int = 0
    iterations: int = -1
    command_checked: bool = False

    @property
    def ok(self) -> bool:
        """True when the solver reported an (possibly inaccurate) optimum that passed the command check."""
        return self.status in SUCCESS_STATUSES

    @property
    def braked(self) -> bool:
        """True when ``u`` is the brake command because no usable answer was found."""
        return self.status in BRAKE_STATUSES


_new_object: Final = object.__new__
"""The fast path builds its :class:`CbfQpResult` by ``object.__new__`` and one ``__dict__.update``: the
frozen dataclass's ``__init__`` sets each field through ``object.__setattr__`` (about 2 µs for twelve
fields).  The object is the same frozen dataclass (equal to one built normally)."""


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
    margins = rows.A[:n] @ u - rows.b[:n]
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


# ------------------------------------------------------------------------- cvxpy reference formulation


def qp_capable_solvers(spec: CbfQpSpec | None = None) -> list[str]:
    """Installed cvxpy solvers that accept the filter's QP (checked by compiling it for each)."""
    import cvxpy as cp

    problem = _build_problem(spec or CbfQpSpec(n_slots=1, v_max=1.0, omega_max=1.0, lookahead=0.1,
                                               alpha=1.0, slack_penalty=1e3))[0]
    usable = []
    for name in cp.installed_solvers():
        try:
            problem.get_problem_data(name)
        except Exception:  # cvxpy raises SolverError (or others) for solvers that cannot take a QP
            continue
        usable.append(name)
    return usable


@dataclass(frozen=True)
class _ProblemParts:
    A: cp.Parameter
    b: cp.Parameter
    u_nom: cp.Parameter
    u: cp.Variable
    slack: cp.Variable


def _build_problem(spec: CbfQpSpec) -> tuple[cp.Problem, _ProblemParts]:
    import cvxpy as cp

    A = cp.Parameter((spec.n_slots, 2), name="A")
    b = cp.Parameter(spec.n_slots, name="b")
    u_nom = cp.Parameter(2, name="u_nom")
    u = cp.Variable(2, name="u")
    slack = cp.Variable(nonneg=True, name="slack")
    # (u − u_nom)ᵀ W (u − u_nom) written as a sum of squares of a parameter-affine expression (DPP).
    deviation = cp.sum_squares(cp.multiply(np.sqrt(spec.weights), u - u_nom))
    bounds = spec.input_bounds
    constraints = [A @ u >= b - slack, u <= bounds, u >= -bounds]
    problem = cp.Problem(cp.Minimize(deviation + spec.slack_penalty * slack), constraints)
    return problem, _ProblemParts(A=A, b=b, u_nom=u_nom, u=u, slack=slack)


class CbfQpFilter:
    """The CBF-QP filter as one DPP cvxpy problem, solved with a cvxpy solver chosen by name.

    The reference formulation (tests, benchmarks, other cvxpy solvers).  ``solver`` is any installed
    cvxpy solver that accepts the QP (``"CLARABEL"`` by default; the name is case-insensitive);
    ``solver_options`` are passed to ``problem.solve`` (for Clarabel they override
    :data:`CLARABEL_SETTINGS`; other solvers run with cvxpy's defaults).  ``solve`` returns a
    :class:`CbfQpResult` and never raises for a solver failure (it brakes instead); ``solve_fast``
    gives the same result through :class:`CbfQpFastPath`.
    """

    def __init__(self, spec: CbfQpSpec, solver: str = "CLARABEL",
                 solver_options: Mapping[str, Any] | None = None) -> None:
        import cvxpy as cp

        if not isinstance(spec, CbfQpSpec):
            raise CbfQpSpecError(f"spec must be a CbfQpSpec, got {type(spec).__name__}")
        if not isinstance(solver, str):
            raise CbfQpSolverNameError(f"solver must be a solver name (str), got {solver!r}")
        installed = list(cp.installed_solvers())
        name = solver.upper()
        if name not in installed:
            raise CbfQpSolverNameError(
                f"solver {solver!r} is not installed; installed cvxpy solvers: {', '.join(installed)}"
            )
        self.spec = spec
        self.solver = name
        defaults = dict(CLARABEL_SETTINGS) if name == "CLARABEL" else {}
        self.solver_options: dict[str, Any] = {**defaults, **(solver_options or {})}
        self.problem, self._parts = _build_problem(spec)
        try:
            self.problem.get_problem_data(name)
        except Exception as exc:  # cvxpy signals an unsuitable solver with SolverError
            raise CbfQpSolverNameError(
                f"solver {name} cannot solve the CBF-QP ({exc}); use one of: "
                f"{', '.join(qp_capable_solvers(spec))}"
            ) from exc
        self._fast: CbfQpFastPath | None = None

    @property
    def parameters(self) -> dict[str, cp.Parameter]:
        """The problem's Parameters by name: ``A``, ``b`` and ``u_nom``."""
        return {"A": self._parts.A, "b": self._parts.b, "u_nom": self._parts.u_nom}

    @property
    def variables(self) -> dict[str, cp.Variable]:
        """The problem's Variables by name: ``u`` (shape (2,)) and ``slack`` (scalar)."""
        return {"u": self._parts.u, "slack": self._parts.slack}

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpResult:
        """Filter ``u_nom = (v_nom, ω_nom)`` at heading ``psi`` against barriers ``h``, ``grad_h``
        (``offsets``: per-row look-ahead distances, see :func:`barrier_rows`)."""
        started = time.perf_counter()
        rows = assemble_rows(self.spec, u_nom, psi, h, grad_h, offsets)
        return self.solve_rows(rows, started)

    def solve_rows(self, rows: CbfQpRows, started: float | None = None) -> CbfQpResult:
        """Solve already assembled slot data with the cvxpy problem."""
        import cvxpy as cp

        started = time.perf_counter() if started is None else started
        parts = self._parts
        parts.A.value = rows.A
        parts.b.value = rows.b
        parts.u_nom.value = rows.u_nom
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                self.problem.solve(solver=self.solver, **self.solver_options)
        except Exception as exc:  # any solver error must brake, never propagate (DESIGN §7)
            return _brake_result(rows, self.solver, f"{type(exc).__name__}: {exc}", started)
        for item in caught:  # cvxpy warns on inaccurate solutions; the status already says so
            logger.debug("cvxpy (%s): %s", self.solver, item.message)
        status = self.problem.status
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return _brake_result(rows, self.solver, f"solver status {status!r}", started)
        solution = _usable_solution(parts.u.value, parts.slack.value)
        if solution is None:
            return _brake_result(rows, self.solver, "solver returned no finite solution", started)
        mapped = FilterStatus.OPTIMAL if status == cp.OPTIMAL else FilterStatus.OPTIMAL_INACCURATE
        iterations = -1
        stats = self.problem.solver_stats
        if stats is not None and stats.num_iters is not None:
            iterations = int(stats.num_iters)
        return _result_from_solution(self.spec, rows, solution[0], solution[1], mapped, self.solver,
                                     started, iterations)

    def solve_fast(self, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpResult:
        """Same problem through :class:`CbfQpFastPath`."""
        if self._fast is None:
            self._fast = CbfQpFastPath(self.spec)
        return self._fast.solve(u_nom, psi, h, grad_h, offsets)


# ------------------------------------------------------------------------------- direct Clarabel path


@dataclass
class _ClarabelLayout:
    """Fixed CSC structure of ``G`` (rows: n_slots barriers, s ≥ 0, v ≤, −v ≤, ω ≤, −ω ≤)."""

    n_slots: int
    indices: np.ndarray = field(init=False)
    indptr: np.ndarray = field(init=False)
    data: np.ndarray = field(init=False)
    rhs: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.n_slots
        barrier_rows = np.arange(n)
        col_v = np.concatenate([barrier_rows, [n + 1, n + 2]])
        col_w = np.concatenate([barrier_rows, [n + 3, n + 4]])
        col_s = np.concatenate([barrier_rows, [n]])
        self.indices = np.concatenate([col_v, col_w, col_s]).astype(np.int64)
        self.indptr = np.array([0, n + 2, 2 * n + 4, 3 * n + 5], dtype=np.int64)
        self.data = np.concatenate([np.zeros(n), [1.0, -1.0], np.zeros(n), [1.0, -1.0],
                                    -np.ones(n), [-1.0]])
        self.rhs = np.zeros(n + 5)

    @property
    def n_rows(self) -> int:
        return self.n_slots + 5


class CbfQpClarabel:
    """The same QP written in Clarabel's standard form and solved with ``clarabel.DefaultSolver``.

    Variables ``x = (v, ω, s)``; ``P = diag(2 w_v, 2 w_ω, 0)`` (upper triangle), ``q = (−2 w_v v_nom,
    −2 w_ω ω_nom, ρ)``; rows of ``G x ≤ g``: ``−A_j u − s ≤ −b_j`` for every slot, ``−s ≤ 0``,
    ``±v ≤ v_max``, ``±ω ≤ ω_max``.  The sparsity of ``G`` is fixed (explicit zeros are kept), only
    its values change between solves.  ``settings`` overrides Clarabel settings by attribute name
    (on top of :data:`CLARABEL_SETTINGS`).  The fast path's fallback.
    """

    def __init__(self, spec: CbfQpSpec, settings: Mapping[str, Any] | None = None) -> None:
        import clarabel
        import scipy.sparse as sp

        if not isinstance(spec, CbfQpSpec):
            raise CbfQpSpecError(f"spec must be a CbfQpSpec, got {type(spec).__name__}")
        self.spec = spec
        self._clarabel = clarabel
        self._csc = sp.csc_matrix
        self._layout = _ClarabelLayout(spec.n_slots)
        weights = spec.weights
        self._P = sp.csc_matrix((2.0 * weights, np.array([0, 1]), np.array([0, 1, 2, 2])), shape=(3, 3))
        self._cones = [clarabel.NonnegativeConeT(self._layout.n_rows)]
        self._settings = clarabel.DefaultSettings()
        self._settings.verbose = False
        for key, value in {**CLARABEL_SETTINGS, **(settings or {})}.items():
            if not hasattr(self._settings, key):
                raise CbfQpSpecError(f"unknown Clarabel setting {key!r}")
            setattr(self._settings, key, value)
        n = spec.n_slots
        self._layout.rhs[n + 1: n + 3] = spec.v_max
        self._layout.rhs[n + 3: n + 5] = spec.omega_max

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpResult:
        """Filter ``u_nom`` (see :meth:`CbfQpFilter.solve`), calling Clarabel directly."""
        started = time.perf_counter()
        rows = assemble_rows(self.spec, u_nom, psi, h, grad_h, offsets)
        return self.solve_rows(rows, started)

    def solve_rows(self, rows: CbfQpRows, started: float | None = None, reason: str = "") -> CbfQpResult:
        """Solve already assembled slot data (``reason`` is carried into the result)."""
        clarabel = self._clarabel
        started = time.perf_counter() if started is None else started
        spec, layout = self.spec, self._layout
        n = spec.n_slots
        data = layout.data.copy()
        data[:n] = -rows.A[:, 0]
        data[n + 2: 2 * n + 2] = -rows.A[:, 1]
        rhs = layout.rhs.copy()
        rhs[:n] = -rows.b
        G = self._csc((data, layout.indices, layout.indptr), shape=(layout.n_rows, 3))
        weights = spec.weights
        q = np.array([-2.0 * weights[0] * rows.u_nom[0], -2.0 * weights[1] * rows.u_nom[1],
                      spec.slack_penalty])
        prefix = f"{reason}; " if reason else ""
        try:
            solution = clarabel.DefaultSolver(self._P, q, G, rhs, self._cones, self._settings).solve()
        except Exception as exc:  # any solver error must brake, never propagate (DESIGN §7)
            return _brake_result(rows, CLARABEL_SOLVER_NAME, f"{prefix}{type(exc).__name__}: {exc}", started)
        status = solution.status
        if status == clarabel.SolverStatus.Solved:
            mapped = FilterStatus.OPTIMAL
        elif status == clarabel.SolverStatus.AlmostSolved:
            mapped = FilterStatus.OPTIMAL_INACCURATE
        else:
            return _brake_result(rows, CLARABEL_SOLVER_NAME, f"{prefix}Clarabel status {status}", started)
        x = np.asarray(solution.x, dtype=float)
        usable = _usable_solution(x[:2], x[2:3]) if x.shape == (3,) else None
        if usable is None:
            return _brake_result(rows, CLARABEL_SOLVER_NAME, f"{prefix}Clarabel returned no finite solution",
                                 started)
        return _result_from_solution(spec, rows, usable[0], usable[1], mapped, CLARABEL_SOLVER_NAME,
                                     started, int(solution.iterations), reason)


# ------------------------------------------------------------------------------------ DAQP fast path


class _Workspace:
    """Preallocated arrays of the fast path for ``k`` barrier rows (built once per row count).

    ``A`` (k × 2, row-major), DAQP's bounds ``bl2 = (−v_max, −ω_max, b)`` (``b`` a view of it) and
    ``bu2``, ``J(ψ)`` (``J_flat`` row-major), the box projection ``u_box``, DAQP's linear cost ``f2`` and
    the arrays of phase 2.  They are overwritten by every solve of the owning filter (a filter is not
    shared between threads).
    """

    __slots__ = ("A", "J", "J_flat", "b", "bl2", "bl3", "bu2", "bu3", "f2", "sense2", "sense3", "u_box")

    def __init__(self, spec: CbfQpSpec, k: int) -> None:
        self.A = np.zeros((k, 2))
        self.bl2 = np.zeros(k + 2)
        self.bl2[:2] = (-spec.v_max, -spec.omega_max)
        self.b = self.bl2[2:]
        self.bu2 = np.concatenate([[spec.v_max, spec.omega_max], np.full(k, _DAQP_INF)])
        self.sense2 = np.zeros(k + 2, dtype=np.int32)
        self.bu3 = np.concatenate([[spec.v_max, spec.omega_max, _DAQP_INF], np.full(k, _DAQP_INF)])
        self.bl3 = np.concatenate([[-spec.v_max, -spec.omega_max, 0.0], np.zeros(k)])
        self.sense3 = np.zeros(k + 3, dtype=np.int32)
        self.J_flat = np.empty(4)
        self.J = self.J_flat.reshape(2, 2)
        self.u_box = np.empty(2)
        self.f2 = np.empty(2)


class CbfQpFastPath:
    """The filter QP on DAQP in two phases, Clarabel as fallback (see the module docstring).

    Only the ``k ≤ n_slots`` real barrier rows are passed to DAQP.  When the box projection
    ``u = clip(u_nom)`` meets every barrier row it is the optimum with ``s = 0`` (the objective is
    separable and no row binds) and DAQP is not called; it is tried first while the previous call was
    idle (no row within ``active_tolerance`` of binding), else DAQP is called first (it returns the
    same projection when that is feasible).  The one bit of state this keeps changes which exact
    method answers, not the answer.  ``settings`` overrides :data:`DAQP_SETTINGS` (read-only after
    construction); ``clarabel_settings`` those of the fallback.
    """

    def __init__(self, spec: CbfQpSpec, settings: Mapping[str, Any] | None = None,
                 clarabel_settings: Mapping[str, Any] | None = None) -> None:
        if not isinstance(spec, CbfQpSpec):
            raise CbfQpSpecError(f"spec must be a CbfQpSpec, got {type(spec).__name__}")
        self.spec = spec
        # Read-only: the hot path passes a lone primal_tol as a keyword (cheaper than unpacking a dict).
        self.settings: Mapping[str, Any] = MappingProxyType({**DAQP_SETTINGS, **(settings or {})})
        self._primal_tol = self.settings.get("primal_tol")
        self._other_settings = self._primal_tol is None or len(self.settings) > 1
        self._clarabel_settings = clarabel_settings
        self._fallback: CbfQpClarabel | None = None
        w = spec.weights
        self._H2 = np.diag(2.0 * w)
        self._H3 = np.diag([2.0 * w[0], 2.0 * w[1], 0.0])
        self._fv, self._fw = -2.0 * spec.weight_v, -2.0 * spec.weight_omega  # f = −2 W u_nom
        self._neg_alpha = np.array(-spec.alpha)  # b = −α h (a 0-d array multiplies faster than a float)
        self._workspaces: dict[int, _Workspace] = {}
        self._box_first = True  # whether the previous call was idle (its box projection met every row)

    def fallback(self) -> CbfQpClarabel:
        """The Clarabel solver used when DAQP fails (built on first use)."""
        if self._fallback is None:
            self._fallback = CbfQpClarabel(self.spec, self._clarabel_settings)
        return self._fallback

    def _workspace(self, k: int) -> _Workspace:
        ws = self._workspaces.get(k)
        if ws is None:
            ws = self._workspaces[k] = _Workspace(self.spec, k)
        return ws

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpResult:
        """Filter ``u_nom`` (see :meth:`CbfQpFilter.solve`; ``offsets``: per-row look-ahead distances).

        Input checks: shapes as in :func:`assemble_rows`; finiteness of ``ψ`` and ``u_nom`` directly, of
        ``∇h`` and ``h`` through the rows (``A = ∇h J(ψ)`` with ``J`` invertible has a non-finite entry
        whenever ``∇h`` has one, ``b = −α h`` likewise) and the sum of the margins ``A u − b`` at the
        box projection or at DAQP's answer (row ``j``'s margin is finite only if ``A_j`` and ``b_j`` are:
        ``±inf · 0`` is nan), or of the rows themselves before any other use of them; only when that
        test fails are the inputs checked one by one, to name the bad one.
        """
        started = _perf_counter()
        spec = self.spec
        try:
            u_arr = np.asarray(u_nom, dtype=float)
            h_arr = np.asarray(h, dtype=float)
            g_arr = np.asarray(grad_h, dtype=float)
        except (TypeError, ValueError):
            u_arr = None
        if (u_arr is None or u_arr.shape != (2,) or h_arr.ndim != 1 or g_arr.shape != (h_arr.shape[0], 2)
                or not (type(psi) is float or isinstance(psi, _REAL_TYPES))):
            u_arr, psi_val, h_arr, g_arr = _checked_inputs(u_nom, psi, h, grad_h)
        else:
            psi_val = float(psi)
        v0, w0 = u_arr.tolist()
        if not math.isfinite(psi_val + v0 + w0):
            _checked_inputs(u_nom, psi, h, grad_h)  # raises, naming the argument
        k = h_arr.shape[0]
        n_dropped = 0
        off = None
        if offsets is not None or k > spec.n_slots:
            off = None if offsets is None else _checked_offsets(offsets, k)
            if k > spec.n_slots:
                _checked_inputs(u_nom, psi, h, grad_h)  # the dropped rows are checked too
                kept = _most_critical(spec, h_arr)
                h_arr, g_arr, n_dropped, k = h_arr[kept], g_arr[kept], k - spec.n_slots, spec.n_slots
                off = None if off is None else off[kept]
        ws = self._workspaces.get(k) or self._workspace(k)
        A, b = ws.A, ws.b
        if off is None:
            c, s = math.cos(psi_val), math.sin(psi_val)
            d = spec.lookahead
            Jf = ws.J_flat  # J(ψ) row-major
            Jf[0], Jf[1], Jf[2], Jf[3] = c, -d * s, s, d * c
            g_arr.dot(ws.J, A)  # the ndarray method skips np.dot's dispatch (a third of its cost here)
        else:
            A[:] = barrier_rows(g_arr, psi_val, spec.lookahead, off)
        np.multiply(h_arr, self._neg_alpha, b)
        # The box projection of u_nom is the optimum whenever it meets every barrier row (all row
        # multipliers zero, s = 0): exact, and the common case of an idle filter, so it is tried first
        # while the previous call was idle; after a call whose rows bound, DAQP is called directly
        # (DAQP returns the box projection too when it is feasible, so both orders give the optimum).
        vm, wm, tol = spec.v_max, spec.omega_max, spec.active_tolerance
        ub0 = vm if v0 > vm else (-vm if v0 < -vm else v0)
        ub1 = wm if w0 > wm else (-wm if w0 < -wm else w0)
        margins = None
        if self._box_first or not k:
            ub = ws.u_box
            ub[0], ub[1] = ub0, ub1
            margins = A.dot(ub)
            margins -= b
            listed = margins.tolist()
            worst = min(listed) if k else math.inf
            total = sum(listed)
            # Row j's margin A_j u − b_j is finite only if A_j and b_j are (±inf·0 is nan): a
            # non-finite sum means a non-finite input (or an overflow).
            if not math.isfinite(total):
                _checked_inputs(u_nom, psi, h, grad_h)  # raises when an input is not finite
                if math.isnan(total):  # min() may step over a nan; a nan margin must not pass
                    worst = math.nan
        if margins is not None and worst >= 0.0:
            v, w, slack, status, iterations = ub0, ub1, 0.0, STATUS_OPTIMAL, 0
            u = np.array((v, w))
        else:
            # Phase 1: the hard QP in u (module docstring).
            f2 = ws.f2
            f2[0], f2[1] = self._fv * v0, self._fw * w0
            try:
                if self._other_settings:
                    x, _, flag, info = daqp.solve(self._H2, f2, A, ws.bu2, ws.bl2, ws.sense2, **self.settings)
                else:
                    x, _, flag, info = daqp.solve(self._H2, f2, A, ws.bu2, ws.bl2, ws.sense2,
                                                  primal_tol=self._primal_tol)
            except Exception as exc:  # any solver error falls back, never propagates (DESIGN §7)
                return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started,
                                           f"DAQP raised {type(exc).__name__}: {exc}", (u_nom, psi, h, grad_h))
            iterations = int(info["iterations"])
            # Σ_j λ_j of the barrier rows (DAQP's lower-bound multipliers are ≤ 0), in plain floats.
            lam = info["lam"].tolist()
            if flag == 1 and lam[0] + lam[1] - sum(lam) <= spec.slack_penalty:
                u, slack, status = np.asarray(x, dtype=float), 0.0, STATUS_OPTIMAL
            else:
                _require_finite(A, b, (u_nom, psi, h, grad_h))
                u, slack, status, iterations, note = self._phase2(ws, iterations)
                if note:
                    return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started, f"DAQP {note}")
            if margins is None:
                margins = A.dot(u)  # the answer is checked on its own margins A u − b
            else:
                A.dot(u, margins)
            margins -= b
            listed = margins.tolist()
            worst = min(listed)  # k >= 1 here
            total = sum(listed)
            if not math.isfinite(total):  # as above: finite rows and a finite u give finite margins
                _checked_inputs(u_nom, psi, h, grad_h)
                if math.isnan(total):
                    worst = math.nan
            v, w = u.tolist()
            # No row within the activity tolerance of binding: the answer is (to that tolerance) the
            # box projection, so the next call tries it first.
            self._box_first = worst > tol
        violation, worst = _violation(spec, v, w, slack, worst, b, v0, w0)
        if violation:
            return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started, f"DAQP answer rejected ({violation})")
        active = abs(v - v0) > tol or abs(w - w0) > tol or worst <= tol
        u.setflags(write=False)
        margins.setflags(write=False)
        h_arr = np.frombuffer(h_arr.tobytes())  # a read-only copy in one step
        result: CbfQpResult = _new_object(CbfQpResult)
        result.__dict__.update(status=status, u=u, slack=slack, active=active, solve_time=_perf_counter() - started,
                               solver=FAST_PATH_SOLVER_NAME, barrier_values=h_arr, cbf_margins=margins, reason="",
                               n_dropped=n_dropped, iterations=iterations, command_checked=not n_dropped)
        return result

    def _from_clarabel(self, A: np.ndarray, b: np.ndarray, u0: np.ndarray, h_arr: np.ndarray, n_dropped: int,
                       started: float, note: str, inputs: tuple[Any, ...] | None = None) -> CbfQpResult:
        """The fallback's answer (itself checked by :func:`command_violation`) for the slot data of ``A, b``;
        ``inputs`` (the caller's arguments) when the rows' finiteness is not yet tested."""
        if inputs is not None:
            _require_finite(A, b, inputs)
        n = self.spec.n_slots
        k = A.shape[0]
        A_full = np.zeros((n, 2))
        b_full = np.full(n, _INACTIVE_ROW_RHS)
        A_full[:k] = A
        b_full[:k] = b
        rows = CbfQpRows(A=A_full, b=b_full, u_nom=_frozen(u0), barrier_values=_frozen(h_arr),
                         kept_indices=np.arange(k), n_dropped=n_dropped)
        return self.fallback().solve_rows(rows, started, f"{note}; answer from Clarabel")

    def _phase2(self, ws: _Workspace, iterations: int) -> tuple[np.ndarray, float, FilterStatus, int, str]:
        """``(u, s, status, iterations, failure note)`` of the penalised problem (positive slack) for the
        rows and linear cost in ``ws``; the note is ``""`` on success."""
        spec = self.spec
        A, b, f2 = ws.A, ws.b, ws.f2
        k = A.shape[0]
        bu3, bl3, sense3 = ws.bu3, ws.bl3, ws.sense3
        # Phase 2: the slack is positive.  DAQP's proximal iterations handle the singular Hessian; the
        # answer is then polished by the KKT system of the active set DAQP reports.
        bl3[3:] = b
        C = np.empty((k, 3))
        C[:, :2] = A
        C[:, 2] = 1.0
        f3 = np.array([float(f2[0]), float(f2[1]), spec.slack_penalty])
        try:
            x, _, flag, info = daqp.solve(self._H3, f3, C, bu3, bl3, sense3, **self.settings)
        except Exception as exc:  # any solver error falls back, never propagates (DESIGN §7)
            return np.zeros(2), 0.0, FilterStatus.SOLVER_FAILED, -1, f"raised {type(exc).__name__}: {exc}"
        iterations += int(info["iterations"])
        if flag != 1:
            return np.zeros(2), 0.0, FilterStatus.SOLVER_FAILED, iterations, f"exit flag {flag}"
        x = np.asarray(x, dtype=float)
        polished = self._polish(C, bu3, bl3, f3, np.asarray(info["lam"], dtype=float), x)
        if polished is not None:
            return polished[:2].copy(), float(polished[2]), FilterStatus.OPTIMAL, iterations, ""
        return x[:2].copy(), float(x[2]), FilterStatus.OPTIMAL_INACCURATE, iterations, ""

    def _polish(self, C: np.ndarray, bu: np.ndarray, bl: np.ndarray, f: np.ndarray, lam: np.ndarray,
                x_daqp: np.ndarray) -> np.ndarray | None:
        """Exact KKT solution on the active set DAQP reports, or ``None`` if none certifies.

        First the constraints with ``λ_i ≠ 0`` (upper bound where ``λ_i > 0``), by decreasing ``|λ_i|``
        while linearly independent (repeated barrier rows are skipped).  At a degenerate vertex those
        may not be the right ones: then every subset of at most three of the constraints that are
        active or nearly active (within 1e-6) at DAQP's answer is tried.  A candidate solves
        ``[[H, G_aᵀ], [G_a, 0]] (x, μ) = (−f, g_a)`` and is kept only if it is primal feasible and its
        multipliers have the right signs (``μ ≥ 0`` on upper bounds, ``≤ 0`` on lower ones): then it
        is a KKT point of the convex QP, hence its optimum.
        """
        G = np.vstack([np.eye(3), C])
        order = np.flatnonzero(lam != 0.0)
        order = order[np.argsort(-np.abs(lam[order]), kind="stable")]
        chosen: list[int] = []
        for i in order:
            if len(chosen) == 3:
                break
            trial = np.array([*chosen, int(i)], dtype=int)
            if np.linalg.matrix_rank(G[trial], tol=1e-10) == len(chosen) + 1:
                chosen.append(int(i))
        x = self._certify(G, bu, bl, f, np.array(chosen, dtype=int), lam[chosen] > 0.0)
        if x is not None:
            return x
        r = G @ x_daqp
        near_upper = (bu - r <= 1e-6 * (1.0 + np.abs(bu))) | (lam > 0.0)
        near_lower = (r - bl <= 1e-6 * (1.0 + np.abs(bl))) | (lam < 0.0)
        candidates = [(int(i), True) for i in np.flatnonzero(near_upper)]
        candidates += [(int(i), False) for i in np.flatnonzero(near_lower & ~near_upper)]
        for size in range(1, 4):
            for subset in itertools.combinations(candidates, size):
                active = np.array([i for i, _ in subset], dtype=int)
                if np.linalg.matrix_rank(G[active], tol=1e-10) < size:
                    continue
                x = self._certify(G, bu, bl, f, active, np.array([up for _, up in subset], dtype=bool))
                if x is not None:
                    return x
        return None

    def _certify(self, G: np.ndarray, bu: np.ndarray, bl: np.ndarray, f: np.ndarray, active: np.ndarray,
                 upper: np.ndarray) -> np.ndarray | None:
        """``x`` of the KKT system of ``active`` (upper bounds where ``upper``) if it is a KKT point."""
        m = active.shape[0]
        K = np.zeros((3 + m, 3 + m))
        K[:3, :3] = self._H3
        K[:3, 3:] = G[active].T
        K[3:, :3] = G[active]
        rhs = np.concatenate([-f, np.where(upper, bu[active], bl[active])])
        try:
            sol = np.linalg.solve(K, rhs)
        except np.linalg.LinAlgError:
            return None
        x, mu = sol[:3], sol[3:]
        r = G @ x
        scale = 1e-9 * (1.0 + np.abs(bl))  # rounding of the KKT solve, far below the command check's τ
        dual_tol = 1e-9 * (1.0 + float(np.max(np.abs(f))))
        if not (np.all(np.isfinite(sol)) and np.all(r >= bl - scale) and np.all(r <= bu + scale)
                and np.all(np.where(upper, mu, -mu) >= -dual_tol)):
            return None
        return x


# ------------------------------------------------------------------------------------------ closed form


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
