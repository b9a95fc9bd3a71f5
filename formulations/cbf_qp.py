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

Solvers.  :class:`CbfQpFilter` solves the cvxpy problem with any installed cvxpy solver that accepts
it (validated at construction).  :class:`CbfQpFastPath` skips cvxpy at solve time: the problem has
three variables, so it writes Clarabel's standard form ``min ½xᵀPx + qᵀx, Gx + z = g, z ≥ 0`` with
``x = (v, ω, s)`` directly (fixed sparsity, explicit zeros kept) and calls ``clarabel.DefaultSolver``.
That was measured faster than updating cvxpy's compiled ``ParamConeProg`` through
``apply_parameters`` (about 0.4 ms for the parameter map alone, against about 0.1 ms for the whole
direct solve); tests check it against ``problem.solve(solver="CLARABEL")`` and an active-set brute
force.  :func:`solve_single_barrier_closed_form` gives the exact solution for at most one barrier when
the input bounds do not bind.

Failure handling.  A solver that raises or ends with a non-optimal status never propagates: the
result carries status ``"solver_failed"``, the reason, and the brake command ``u = (0, 0)``
(``v = 0`` and ``ω = 0``; then ``ṗ = 0`` and ``ḣ_j = 0``, so a currently safe robot stays safe).
Bad options and bad inputs raise :class:`CbfQpSpecError`, :class:`CbfQpSolverNameError` and
:class:`CbfQpInputError` (all :class:`ValueError`).
"""

from __future__ import annotations

import logging
import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Final

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp

logger = logging.getLogger(__name__)

STATUS_OPTIMAL: Final = "optimal"
STATUS_OPTIMAL_INACCURATE: Final = "optimal_inaccurate"
STATUS_SOLVER_FAILED: Final = "solver_failed"
STATUS_NOT_APPLICABLE: Final = "not_applicable"
SUCCESS_STATUSES: Final = frozenset({STATUS_OPTIMAL, STATUS_OPTIMAL_INACCURATE})

FAST_PATH_SOLVER_NAME: Final = "CLARABEL-direct"
CLOSED_FORM_SOLVER_NAME: Final = "closed-form"

_INACTIVE_ROW_RHS: Final = -1.0

CLARABEL_SETTINGS: Final[Mapping[str, float]] = {
    "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12, "tol_ktratio": 1e-9,
}
"""Clarabel tolerances used by both the cvxpy path and the fast path.

Clarabel's defaults (1e-8) leave ``u`` up to ~1e-5 off the optimum on nearly degenerate instances
(a bound or barrier that barely binds, a weak weight); these cost about two more interior-point
iterations and put ``u`` within ~1e-8 of an exact active-set solution.  Stalled runs still end as
``AlmostSolved`` (Clarabel's reduced tolerances), reported as ``"optimal_inaccurate"``.
"""


class CbfQpError(ValueError):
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
    the default 1e-7 keeps solver noise from flagging an idle filter.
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

    def __post_init__(self) -> None:
        if isinstance(self.n_slots, bool) or not isinstance(self.n_slots, (int, np.integer)):
            raise CbfQpSpecError(f"n_slots must be an integer >= 1, got {self.n_slots!r}")
        if self.n_slots < 1:
            raise CbfQpSpecError(f"n_slots must be at least 1, got {self.n_slots}")
        for name in ("v_max", "omega_max", "lookahead", "alpha", "slack_penalty", "weight_v",
                     "weight_omega", "active_tolerance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
                raise CbfQpSpecError(f"{name} must be a positive finite number, got {value!r}")
            if not (math.isfinite(float(value)) and float(value) > 0.0):
                raise CbfQpSpecError(f"{name} must be a positive finite number, got {value!r}")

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


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=float, copy=True)
    out.setflags(write=False)
    return out


def _as_finite_array(value: Any, name: str, shape: tuple[int | None, ...]) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise CbfQpInputError(f"{name} must be numeric with shape {shape}; got {value!r}") from exc
    if array.ndim != len(shape) or any(n is not None and n != m for n, m in zip(shape, array.shape, strict=True)):
        readable = tuple("k" if n is None else n for n in shape)
        raise CbfQpInputError(f"{name} must have shape {readable}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise CbfQpInputError(f"{name} must be finite, got {array!r}")
    return array


def assemble_rows(spec: CbfQpSpec, u_nom: Any, psi: Any, h: Any, grad_h: Any) -> CbfQpRows:
    """Validate the inputs and fill the slots: ``A_j = ∇h_jᵀ J(ψ)``, ``b_j = −α h_j``.

    ``u_nom`` has shape (2,), ``psi`` is a finite scalar, ``h`` shape (k,), ``grad_h`` shape (k, 2).
    With ``k > n_slots`` the ``n_slots`` barriers of smallest ``h`` are kept (a warning is logged).
    """
    u_nom_arr = _as_finite_array(u_nom, "u_nom", (2,))
    psi_arr = _as_finite_array(psi, "psi", ())
    h_arr = _as_finite_array(h, "h", (None,))
    grad_arr = _as_finite_array(grad_h, "grad_h", (h_arr.shape[0], 2))
    k = h_arr.shape[0]
    if k > spec.n_slots:
        kept = np.sort(np.argsort(h_arr, kind="stable")[: spec.n_slots])
        logger.warning(
            "%d barriers given for %d slots: keeping the %d most critical (smallest h), dropping %d "
            "with h >= %.4g; raise n_slots to keep them all",
            k, spec.n_slots, spec.n_slots, k - spec.n_slots,
            float(np.min(np.delete(h_arr, kept))),
        )
    else:
        kept = np.arange(k)
    jac = lookahead_jacobian(float(psi_arr), spec.lookahead)
    A = np.zeros((spec.n_slots, 2))
    b = np.full(spec.n_slots, _INACTIVE_ROW_RHS)
    n_used = kept.shape[0]
    A[:n_used] = grad_arr[kept] @ jac
    b[:n_used] = -spec.alpha * h_arr[kept]
    return CbfQpRows(A=A, b=b, u_nom=u_nom_arr, barrier_values=_frozen(h_arr[kept]),
                     kept_indices=kept, n_dropped=int(k - n_used))


@dataclass(frozen=True)
class CbfQpResult:
    """Outcome of one filter solve.

    ``status`` is ``"optimal"``, ``"optimal_inaccurate"``, ``"solver_failed"`` (then ``u`` is the
    brake command (0, 0), ``slack`` 0 and ``reason`` says why) or, for the closed form only,
    ``"not_applicable"`` (more than one barrier or a binding input bound; ``u`` is then (0, 0) too).
    ``u = (v, ω)``; ``slack`` the shared slack ``s``; ``active`` whether the input changed or a
    barrier binds (see :attr:`CbfQpSpec.active_tolerance`); ``solve_time`` wall-clock seconds of the
    whole call; ``solver`` the solver's name; ``barrier_values`` the kept ``h_j``; ``cbf_margins`` the
    achieved ``∇h_jᵀ J u + α h_j`` of the kept barriers (≥ −slack up to solver accuracy);
    ``n_dropped`` barriers that did not fit into the slots; ``iterations`` when the solver reports it.
    """

    status: str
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

    @property
    def ok(self) -> bool:
        """True when the solver reported an (possibly inaccurate) optimum."""
        return self.status in SUCCESS_STATUSES


def _result_from_solution(
    spec: CbfQpSpec, rows: CbfQpRows, u: np.ndarray, slack: float, status: str, solver: str,
    started: float, iterations: int = -1,
) -> CbfQpResult:
    n = rows.n_used
    margins = rows.A[:n] @ u - rows.b[:n]
    tol = spec.active_tolerance
    changed = bool(np.max(np.abs(u - rows.u_nom)) > tol)
    binding = bool(n > 0 and np.min(margins + slack) <= tol)
    return CbfQpResult(
        status=status, u=_frozen(u), slack=float(max(slack, 0.0)), active=changed or binding,
        solve_time=time.perf_counter() - started, solver=solver, barrier_values=rows.barrier_values,
        cbf_margins=_frozen(margins), n_dropped=rows.n_dropped, iterations=iterations,
    )


def _brake_result(rows: CbfQpRows, solver: str, reason: str, started: float,
                  status: str = STATUS_SOLVER_FAILED) -> CbfQpResult:
    n = rows.n_used
    level = logging.WARNING if status == STATUS_SOLVER_FAILED else logging.DEBUG
    logger.log(level, "CBF-QP %s (%s): %s; returning v = 0, omega = 0", status, solver, reason)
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


def qp_capable_solvers(spec: CbfQpSpec | None = None) -> list[str]:
    """Installed cvxpy solvers that accept the filter's QP (checked by compiling it for each)."""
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

    ``solver`` is any installed cvxpy solver that accepts the QP (``"CLARABEL"`` by default; the
    name is case-insensitive); ``solver_options`` are passed to ``problem.solve`` (for Clarabel they
    override :data:`CLARABEL_SETTINGS`; other solvers run with cvxpy's defaults).  ``solve`` returns
    a :class:`CbfQpResult` and never raises for a solver failure (it brakes instead);
    ``solve_fast`` gives the same result through :class:`CbfQpFastPath`.
    """

    def __init__(self, spec: CbfQpSpec, solver: str = "CLARABEL",
                 solver_options: Mapping[str, Any] | None = None) -> None:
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

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any) -> CbfQpResult:
        """Filter ``u_nom = (v_nom, ω_nom)`` at heading ``psi`` against barriers ``h``, ``grad_h``."""
        started = time.perf_counter()
        rows = assemble_rows(self.spec, u_nom, psi, h, grad_h)
        return self.solve_rows(rows, started)

    def solve_rows(self, rows: CbfQpRows, started: float | None = None) -> CbfQpResult:
        """Solve already assembled slot data with the cvxpy problem."""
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
        mapped = STATUS_OPTIMAL if status == cp.OPTIMAL else STATUS_OPTIMAL_INACCURATE
        iterations = -1
        stats = self.problem.solver_stats
        if stats is not None and stats.num_iters is not None:
            iterations = int(stats.num_iters)
        return _result_from_solution(self.spec, rows, solution[0], solution[1], mapped, self.solver,
                                     started, iterations)

    def solve_fast(self, u_nom: Any, psi: Any, h: Any, grad_h: Any) -> CbfQpResult:
        """Same problem through :class:`CbfQpFastPath` (Clarabel called directly)."""
        if self._fast is None:
            self._fast = CbfQpFastPath(self.spec)
        return self._fast.solve(u_nom, psi, h, grad_h)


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


class CbfQpFastPath:
    """The same QP written in Clarabel's standard form and solved with ``clarabel.DefaultSolver``.

    Variables ``x = (v, ω, s)``; ``P = diag(2 w_v, 2 w_ω, 0)`` (upper triangle), ``q = (−2 w_v v_nom,
    −2 w_ω ω_nom, ρ)``; rows of ``G x ≤ g``: ``−A_j u − s ≤ −b_j`` for every slot, ``−s ≤ 0``,
    ``±v ≤ v_max``, ``±ω ≤ ω_max``.  The sparsity of ``G`` is fixed (explicit zeros are kept), only
    its values change between solves.  ``settings`` overrides Clarabel settings by attribute name
    (on top of :data:`CLARABEL_SETTINGS`).
    """

    def __init__(self, spec: CbfQpSpec, settings: Mapping[str, Any] | None = None) -> None:
        if not isinstance(spec, CbfQpSpec):
            raise CbfQpSpecError(f"spec must be a CbfQpSpec, got {type(spec).__name__}")
        self.spec = spec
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

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any) -> CbfQpResult:
        """Filter ``u_nom`` (see :meth:`CbfQpFilter.solve`), calling Clarabel directly."""
        started = time.perf_counter()
        rows = assemble_rows(self.spec, u_nom, psi, h, grad_h)
        return self.solve_rows(rows, started)

    def solve_rows(self, rows: CbfQpRows, started: float | None = None) -> CbfQpResult:
        """Solve already assembled slot data."""
        started = time.perf_counter() if started is None else started
        spec, layout = self.spec, self._layout
        n = spec.n_slots
        data = layout.data.copy()
        data[:n] = -rows.A[:, 0]
        data[n + 2: 2 * n + 2] = -rows.A[:, 1]
        rhs = layout.rhs.copy()
        rhs[:n] = -rows.b
        G = sp.csc_matrix((data, layout.indices, layout.indptr), shape=(layout.n_rows, 3))
        weights = spec.weights
        q = np.array([-2.0 * weights[0] * rows.u_nom[0], -2.0 * weights[1] * rows.u_nom[1],
                      spec.slack_penalty])
        try:
            solution = clarabel.DefaultSolver(self._P, q, G, rhs, self._cones, self._settings).solve()
        except Exception as exc:  # any solver error must brake, never propagate (DESIGN §7)
            return _brake_result(rows, FAST_PATH_SOLVER_NAME, f"{type(exc).__name__}: {exc}", started)
        status = solution.status
        if status == clarabel.SolverStatus.Solved:
            mapped = STATUS_OPTIMAL
        elif status == clarabel.SolverStatus.AlmostSolved:
            mapped = STATUS_OPTIMAL_INACCURATE
        else:
            return _brake_result(rows, FAST_PATH_SOLVER_NAME, f"Clarabel status {status}", started)
        x = np.asarray(solution.x, dtype=float)
        usable = _usable_solution(x[:2], x[2:3]) if x.shape == (3,) else None
        if usable is None:
            return _brake_result(rows, FAST_PATH_SOLVER_NAME, "Clarabel returned no finite solution",
                                 started)
        return _result_from_solution(spec, rows, usable[0], usable[1], mapped, FAST_PATH_SOLVER_NAME,
                                     started, int(solution.iterations))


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
    one_slot = CbfQpSpec(n_slots=1, v_max=spec.v_max, omega_max=spec.omega_max,
                         lookahead=spec.lookahead, alpha=spec.alpha, slack_penalty=spec.slack_penalty,
                         weight_v=spec.weight_v, weight_omega=spec.weight_omega,
                         active_tolerance=spec.active_tolerance)
    h_arr = _as_finite_array(h, "h", (None,))
    if h_arr.shape[0] > 1:
        rows = assemble_rows(spec, u_nom, psi, h, grad_h)
        return _brake_result(rows, CLOSED_FORM_SOLVER_NAME,
                             f"{h_arr.shape[0]} barriers; the closed form handles at most one", started,
                             STATUS_NOT_APPLICABLE)
    rows = assemble_rows(one_slot, u_nom, psi, h, grad_h)
    u0 = rows.u_nom
    inv_w = 1.0 / spec.weights
    u, slack = u0.copy(), 0.0
    if rows.n_used == 1:
        a, b = rows.A[0], float(rows.b[0])
        deficit = b - float(a @ u0)
        curvature = float(a @ (inv_w * a))
        if deficit > 0.0:
            if curvature <= 0.0:
                slack = deficit
            else:
                multiplier = min(2.0 * deficit / curvature, spec.slack_penalty)
                u = u0 + 0.5 * multiplier * inv_w * a
                slack = max(b - float(a @ u), 0.0)
    if np.any(np.abs(u) > spec.input_bounds):
        return _brake_result(rows, CLOSED_FORM_SOLVER_NAME,
                             "an input bound binds; the closed form ignores bounds", started,
                             STATUS_NOT_APPLICABLE)
    return _result_from_solution(spec, rows, u, slack, STATUS_OPTIMAL, CLOSED_FORM_SOLVER_NAME, started)
