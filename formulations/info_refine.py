"""CasADi/IPOPT NLP of the informative-path refinement (docs/concepts/informative-planning.md#refinement).

The tree planner (docs/concepts/informative-planning.md#the-tree) returns waypoints ``w(0..F)`` with ``w(0) = x0``.
This module refines
``w(1..F)`` for one target object ``i`` by solving

.. math::

    \\min_{w(1..F)} \\; J = \\sum_{k=0}^{F} \\log\\det \\Sigma_i(k+1)

    \\text{s.t.}\\quad \\Omega(0) = \\Sigma_i(0)^{-1},\\qquad
    \\Omega(k+1) = \\Omega(k) + \\mathrm{vis}(k)\\, s(w(k))\\, \\sigma(w(k))^{-2} I_2,
    \\qquad \\Sigma_i(k+1) = \\Omega(k+1)^{-1}\\quad (k = 0..F)

    \\log\\det \\Sigma_i(F+1) \\le \\log \\varepsilon

    \\|w(k+1) - w(k)\\| \\le \\delta_{max},\\quad A_k w(k) \\le b_k,\\quad A_k w(k+1) \\le b_k
    \\qquad (k = 0..F-1)

with the indexing of the paper (eq. Prob1): the measurement taken at waypoint ``w(k)`` produces
``Σ(k+1) = ξ(w(k), Σ(k))`` for ``k = 0..F``, so there are ``F + 1`` measurements and ``F + 1`` cost
terms; ``w(0) = x0`` is fixed, so the first measurement (and the first cost term) is a constant.

Camera model (docs/concepts/models.md#camera), evaluated at the offline mean ``μ`` (the prior mean, Assumption 1):

* distance ``d(w) = sqrt(‖w − μ‖² + η²)`` — the Euclidean distance smoothed at ``w = μ`` by
  ``η = distance_smoothing`` (``0 ≤ d − ‖w − μ‖ ≤ min(η, η²/(2‖w − μ‖))``, so the bias vanishes away
  from the mean; it keeps the NLP twice differentiable where the robot would stand on the mean, and
  it is monotone in ``‖w − μ‖`` so it moves no minimiser of the distance);
* noise ``σ(w) = σ0 + κ d(w)``, ``R = σ² I₂``; since ``R`` is isotropic the information a
  measurement adds is ``R⁻¹ = σ⁻² I₂`` whatever the heading;
* sensing range smoothed by ``s(w) = sigmoid((range − d(w))/τ) = ½ (1 + tanh((range − d)/(2τ)))``
  (the tanh form cannot overflow far out of range);
* line of sight is *not* smoothed: ``vis(k) ∈ {0, 1}`` is a parameter, 1 where the tree's waypoint saw
  the object (the caller's cell then keeps ``w(k)`` in the visible region), 0 where it did not (the
  waypoint adds no information).

Because every increment is a scalar times ``I₂``, ``Ω(k+1) = Ω(0) + G(k) I₂`` with the cumulative
gain ``G(k) = Σ_{j≤k} vis(j) s(w(j)) σ(w(j))⁻²``.  With ``Ω(0) = [[a, b], [b, c]]`` (a general SPD
prior, not necessarily isotropic) the closed-form 2×2 determinant gives
``log det Σ_i(k+1) = −log((a + G(k)) (c + G(k)) − b²)``; no CasADi ``det``/``inv`` is used.

Only the target object's 2×2 block is carried.  With a block-diagonal prior the objects are
independent and each measurement is of one object, so the other objects' information never enters
``Σ_i``; carrying them would add cost and change nothing in this NLP.

Constraint handling:

* the step bound is written ``(‖w(k+1) − w(k)‖² − δ²) / (2δ) ≤ 0`` (smooth, and in metres near the
  boundary);
* cell rows are normalised to unit normals (so their violation is in metres); cells with fewer rows
  than the built shape are padded with the inactive row ``0·w ≤ 1``;
* ``w(0) ∈ C_0`` involves no decision variable, so it is not put in the NLP; instead the problem
  validation rejects an ``x0`` outside ``C_0`` (the segment from ``x0`` would not be covered).

The NLP is built once per shape ``(F, cell rows)`` and solver options, with every number of the
problem a symbolic parameter, as an SX graph (the expanded form) solved by IPOPT; built solvers live
in an :class:`InfoRefineSolverCache` the caller owns.  :func:`solve_info_refine` never raises on an
IPOPT failure: it returns ``success=False`` with IPOPT's return status.

This module imports only numpy and casadi (it is ``rip_opt.formulations.info_refine``).
"""

from __future__ import annotations

import logging
import math
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rip_opt.formulations._validation import finite_array, integer, positive, readonly
from rip_opt.formulations.enums import TextEnum
from rip_opt.formulations.errors import RipOptError

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]



class IpoptStatus(TextEnum):
    """IPOPT's ``return_status`` as CasADi reports it, plus ``casadi_error`` (CasADi raised during the
    solve), ``unknown`` (a status this list does not know; the raw text goes to the message) and
    ``not_solved`` (no solve happened).

    A ``str`` enum: members compare equal to IPOPT's strings and print as them.
    """

    SOLVE_SUCCEEDED = "Solve_Succeeded"
    SOLVED_TO_ACCEPTABLE_LEVEL = "Solved_To_Acceptable_Level"
    INFEASIBLE_PROBLEM_DETECTED = "Infeasible_Problem_Detected"
    SEARCH_DIRECTION_BECOMES_TOO_SMALL = "Search_Direction_Becomes_Too_Small"
    DIVERGING_ITERATES = "Diverging_Iterates"
    USER_REQUESTED_STOP = "User_Requested_Stop"
    FEASIBLE_POINT_FOUND = "Feasible_Point_Found"
    MAXIMUM_ITERATIONS_EXCEEDED = "Maximum_Iterations_Exceeded"
    RESTORATION_FAILED = "Restoration_Failed"
    ERROR_IN_STEP_COMPUTATION = "Error_In_Step_Computation"
    MAXIMUM_CPUTIME_EXCEEDED = "Maximum_CpuTime_Exceeded"
    MAXIMUM_WALLTIME_EXCEEDED = "Maximum_WallTime_Exceeded"
    NOT_ENOUGH_DEGREES_OF_FREEDOM = "Not_Enough_Degrees_Of_Freedom"
    INVALID_PROBLEM_DEFINITION = "Invalid_Problem_Definition"
    INVALID_OPTION = "Invalid_Option"
    INVALID_NUMBER_DETECTED = "Invalid_Number_Detected"
    UNRECOVERABLE_EXCEPTION = "Unrecoverable_Exception"
    NONIPOPT_EXCEPTION_THROWN = "NonIpopt_Exception_Thrown"
    INSUFFICIENT_MEMORY = "Insufficient_Memory"
    INTERNAL_ERROR = "Internal_Error"
    CASADI_ERROR = "casadi_error"
    UNKNOWN = "unknown"
    NOT_SOLVED = "not_solved"
    """No NLP was solved (a caller's record before or without a solve; never IPOPT's answer)."""

    @property
    def text(self) -> str:
        """IPOPT's status string; ``""`` for ``NOT_SOLVED`` (what CSV cells and old mappings hold)."""
        return "" if self is IpoptStatus.NOT_SOLVED else self.value

    @property
    def converged(self) -> bool:
        """Whether IPOPT reports a solved NLP (:data:`SUCCESS_STATUSES`)."""
        return self in SUCCESS_STATUSES

    @classmethod
    def parse(cls, text: object) -> IpoptStatus:
        """The member of ``text`` (IPOPT's status string), ``UNKNOWN`` for one not listed."""
        try:
            return cls(str(text))
        except ValueError:
            return cls.UNKNOWN


SUCCESS_STATUSES: frozenset[IpoptStatus] = frozenset(
    {IpoptStatus.SOLVE_SUCCEEDED, IpoptStatus.SOLVED_TO_ACCEPTABLE_LEVEL})
"""The IPOPT statuses that count as a solved NLP (the point is also checked for feasibility); the
one success set of the project (the refinement, its benchmark study and the solver probe use it).
Members are ``str``, so ``"Solve_Succeeded" in SUCCESS_STATUSES`` holds."""

#: Linear solvers IPOPT may be asked for (only MUMPS ships with the CasADi wheels).
KNOWN_LINEAR_SOLVERS: frozenset[str] = frozenset({"mumps", "ma27", "ma57", "ma77", "ma86", "ma97", "pardiso", "spral"})

_SYMMETRY_RTOL = 1e-9
_X0_IN_CELL_TOL = 1e-6


# --------------------------------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------------------------------


class InfoRefineError(RipOptError, ValueError):
    """Base class of the errors raised by this formulation (bad input, never a solver failure)."""


class InfoRefineProblemError(InfoRefineError):
    """An :class:`InfoRefineProblem` field has a wrong shape, a non-finite or out-of-range value."""


class InfoRefineOptionsError(InfoRefineError):
    """An :class:`InfoRefineOptions` value is invalid or an unknown option name was given."""


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


def _float_array(value: Any, name: str, shape: tuple[int | None, ...], hint: str) -> FloatArray:
    return finite_array(value, name, shape, InfoRefineProblemError, hint)


def _positive(value: Any, name: str, *, allow_zero: bool = False) -> float:
    return positive(value, name, InfoRefineProblemError, allow_zero=allow_zero)


def _normalised_cell(cell: Any, k: int) -> tuple[FloatArray, FloatArray]:
    """Cell ``k`` as ``(A, b)`` with unit row normals; zero rows become the inactive ``0·w ≤ 1``."""
    try:
        a_raw, b_raw = cell
    except (TypeError, ValueError) as exc:
        raise InfoRefineProblemError(
            f"cells[{k}] must be a pair (A, b) with A of shape (m, 2) and b of shape (m,); got {cell!r}"
        ) from exc
    a = _float_array(a_raw, f"cells[{k}] A", (None, 2), "(m, 2)")
    b = _float_array(b_raw, f"cells[{k}] b", (a.shape[0],), f"({a.shape[0]},) matching A's rows")
    norms = np.linalg.norm(a, axis=1)
    scale = max(1.0, float(np.max(np.abs(a))) if a.size else 1.0)
    zero = norms <= 1e-12 * scale
    bad = zero & (b < 0.0)
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise InfoRefineProblemError(
            f"cells[{k}] row {row} reads 0·w <= {b[row]:g}, which no point satisfies: the cell is empty; "
            "remove the row or fix the half-plane"
        )
    safe = np.where(zero, 1.0, norms)
    a_n = np.where(zero[:, None], 0.0, a / safe[:, None])
    b_n = np.where(zero, 1.0, b / safe)
    return readonly(a_n), readonly(b_n)


# --------------------------------------------------------------------------------------------------
# problem, options, result
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class InfoRefineProblem:
    """One refinement instance (numbers in metres; docs/concepts/informative-planning.md#refinement).

    ``x0`` (2,) is the fixed start ``w(0)``; ``waypoints_init`` (F, 2) the tree's ``w(1..F)`` (the warm
    start); ``prior_cov`` (2, 2) the target object's prior covariance ``Σ_i(0)`` (SPD); ``mean`` (2,)
    its offline mean ``μ``; ``cells`` a sequence of ``F`` pairs ``(A_k, b_k)``, ``A_k`` (m_k, 2),
    ``b_k`` (m_k,), the convex cell ``{w : A_k w ≤ b_k}`` holding both ``w(k)`` and ``w(k+1)``;
    ``vis`` (F+1,) the 0/1 line-of-sight flag of ``w(0..F)``; ``sensing_range``, ``sigma0``,
    ``kappa`` (≥ 0), ``tau`` (sigmoid width), ``step_max`` (δ_max), ``epsilon`` (terminal bound on
    ``det Σ_i(F+1)``) and ``distance_smoothing`` (η of the smoothed distance) are scalars.

    Arrays are converted to read-only float arrays; cell rows are stored normalised to unit normals.
    Raises :class:`InfoRefineProblemError` with what to change on any invalid field.
    """

    x0: FloatArray
    waypoints_init: FloatArray
    prior_cov: FloatArray
    mean: FloatArray
    cells: tuple[tuple[FloatArray, FloatArray], ...]
    vis: FloatArray
    sensing_range: float
    sigma0: float
    kappa: float
    tau: float
    step_max: float
    epsilon: float
    distance_smoothing: float = 1e-2

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "x0", readonly(_float_array(self.x0, "x0", (2,), "(2,)")))
        wps = _float_array(self.waypoints_init, "waypoints_init", (None, 2), "(F, 2) with F >= 1")
        if wps.shape[0] < 1:
            raise InfoRefineProblemError("waypoints_init must hold at least one waypoint (F >= 1); got 0")
        set_(self, "waypoints_init", readonly(wps))
        horizon = wps.shape[0]

        cov = _float_array(self.prior_cov, "prior_cov", (2, 2), "(2, 2)")
        if abs(cov[0, 1] - cov[1, 0]) > _SYMMETRY_RTOL * max(1.0, float(np.max(np.abs(cov)))):
            raise InfoRefineProblemError(f"prior_cov must be symmetric; got {cov.tolist()}")
        cov = 0.5 * (cov + cov.T)
        if cov[0, 0] <= 0.0 or cov[0, 0] * cov[1, 1] - cov[0, 1] ** 2 <= 0.0:
            raise InfoRefineProblemError(
                f"prior_cov must be positive definite (det > 0, diagonal > 0); got {cov.tolist()}"
            )
        set_(self, "prior_cov", readonly(cov))
        set_(self, "mean", readonly(_float_array(self.mean, "mean", (2,), "(2,)")))

        if isinstance(self.cells, np.ndarray) or not isinstance(self.cells, Sequence):
            raise InfoRefineProblemError(
                f"cells must be a sequence of {horizon} pairs (A_k, b_k), one per segment; "
                f"got {type(self.cells).__name__}"
            )
        if len(self.cells) != horizon:
            raise InfoRefineProblemError(
                f"cells must hold one (A_k, b_k) per segment w(k)->w(k+1), k = 0..F-1: expected "
                f"{horizon} (F = len(waypoints_init)), got {len(self.cells)}"
            )
        set_(self, "cells", tuple(_normalised_cell(cell, k) for k, cell in enumerate(self.cells)))

        vis = _float_array(self.vis, "vis", (horizon + 1,), f"({horizon + 1},) = (F+1,), one per w(0..F)")
        if not np.all((vis == 0.0) | (vis == 1.0)):
            raise InfoRefineProblemError(f"vis must hold only 0 or 1 (line of sight per waypoint); got {vis}")
        set_(self, "vis", readonly(vis))

        for name in ("sensing_range", "sigma0", "tau", "step_max", "epsilon", "distance_smoothing"):
            set_(self, name, _positive(getattr(self, name), name))
        set_(self, "kappa", _positive(self.kappa, "kappa", allow_zero=True))

        a0, b0 = self.cells[0]
        if a0.shape[0]:
            excess = float(np.max(a0 @ self.x0 - b0))
            if excess > _X0_IN_CELL_TOL:
                raise InfoRefineProblemError(
                    f"x0 = {self.x0.tolist()} lies outside cells[0] by {excess:.3g} m; the first cell must "
                    "contain the start so the first segment is covered"
                )

    @property
    def horizon(self) -> int:
        """F, the number of free waypoints ``w(1..F)``."""
        return int(self.waypoints_init.shape[0])

    @property
    def cell_rows(self) -> int:
        """Largest number of half-planes in one cell (at least 1)."""
        return max(1, max(a.shape[0] for a, _ in self.cells))

    @property
    def prior_information(self) -> FloatArray:
        """``Ω(0) = Σ_i(0)⁻¹`` by the closed-form 2×2 inverse ``[[c, −b], [−b, a]] / (ac − b²)``."""
        (a, b), (_, c) = self.prior_cov
        det = a * c - b * b
        return np.array([[c, -b], [-b, a]]) / det


@dataclass(frozen=True)
class InfoRefineOptions:
    """IPOPT settings of the refinement.

    ``max_iter``, ``max_cpu_time`` (s) and ``max_wall_time`` (s, ``None`` = no wall limit) bound IPOPT;
    ``tol`` is its convergence tolerance; ``feasibility_tol`` the largest constraint violation (m for
    the cells and steps, log units for the terminal bound) a solution may have to count as a success
    (IPOPT's ``constr_viol_tol`` is set to a tenth of it); ``linear_solver`` IPOPT's linear solver;
    ``warm_start`` seeds IPOPT with the tree path (else every waypoint starts at ``x0``);
    ``print_level`` IPOPT's verbosity (0..12); ``cell_rows`` pads every cell to this many rows so
    problems with different cell sizes share one built solver (``None``: the problem's largest cell).

    Build from a mapping with :meth:`from_mapping`, which rejects unknown keys.
    """

    max_iter: int = 200
    max_cpu_time: float = 2.0
    max_wall_time: float | None = None
    tol: float = 1e-6
    feasibility_tol: float = 1e-6
    linear_solver: str = "mumps"
    warm_start: bool = True
    print_level: int = 0
    cell_rows: int | None = None

    def __post_init__(self) -> None:
        error = InfoRefineOptionsError
        set_ = object.__setattr__
        set_(self, "max_iter", integer(self.max_iter, "option max_iter", error, 1))
        set_(self, "print_level", integer(self.print_level, "option print_level", error, 0, 12))
        for name in ("max_cpu_time", "tol", "feasibility_tol"):
            set_(self, name, positive(getattr(self, name), f"option {name}", error))
        if self.max_wall_time is not None:
            set_(self, "max_wall_time", positive(self.max_wall_time, "option max_wall_time", error))
        if self.cell_rows is not None:
            set_(self, "cell_rows", integer(self.cell_rows, "option cell_rows", error, 1))
        if not isinstance(self.warm_start, bool):
            raise InfoRefineOptionsError(f"option warm_start must be true or false; got {self.warm_start!r}")
        if not isinstance(self.linear_solver, str) or self.linear_solver not in KNOWN_LINEAR_SOLVERS:
            raise InfoRefineOptionsError(
                f"option linear_solver must be one of {sorted(KNOWN_LINEAR_SOLVERS)} (mumps ships with "
                f"CasADi); got {self.linear_solver!r}"
            )

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any]) -> InfoRefineOptions:
        """Options from a mapping of option names; unknown names raise :class:`InfoRefineOptionsError`."""
        if not isinstance(mapping, Mapping):
            raise InfoRefineOptionsError(f"options must be a mapping of names to values; got {mapping!r}")
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(str(key) for key in mapping if key not in allowed)
        if unknown:
            raise InfoRefineOptionsError(f"unknown info_refine option(s) {unknown}; allowed: {sorted(allowed)}")
        return cls(**dict(mapping))

    def solver_key(self) -> tuple[Any, ...]:
        """The options that are baked into a built solver (``warm_start`` and ``cell_rows`` are not)."""
        return (
            self.max_iter,
            self.max_cpu_time,
            self.max_wall_time,
            self.tol,
            self.feasibility_tol,
            self.linear_solver,
            self.print_level,
        )

    def ipopt_options(self) -> dict[str, Any]:
        """The ``nlpsol`` option dictionary (IPOPT with the chosen linear solver, silent)."""
        opts: dict[str, Any] = {
            "expand": True,
            "print_time": False,
            "error_on_fail": False,
            "ipopt.print_level": self.print_level,
            "ipopt.sb": "yes",
            "ipopt.linear_solver": self.linear_solver,
            "ipopt.max_iter": self.max_iter,
            "ipopt.max_cpu_time": self.max_cpu_time,
            "ipopt.tol": self.tol,
            "ipopt.constr_viol_tol": 0.1 * self.feasibility_tol,
        }
        if self.max_wall_time is not None:
            opts["ipopt.max_wall_time"] = self.max_wall_time
        return opts


@dataclass(frozen=True)
class InfoRefineShape:
    """What a built solver depends on besides its options: horizon F and rows per cell."""

    horizon: int
    cell_rows: int


@dataclass(frozen=True, eq=False)
class InfoRefineResult:
    """Outcome of :func:`solve_info_refine`.

    ``status`` is IPOPT's ``return_status`` (:class:`IpoptStatus`; ``CASADI_ERROR`` when CasADi raised
    during the solve); ``success`` is true iff the status is in :data:`SUCCESS_STATUSES`, the point is finite and
    its largest constraint violation ``max_violation`` is at most ``feasibility_tol``.  ``waypoints``
    (F, 2) is IPOPT's last iterate ``w(1..F)``; ``objective`` the smoothed ``Σ_k log det Σ_i(k+1)``
    and ``log_det_terminal`` the smoothed ``log det Σ_i(F+1)`` there; ``solve_time`` the wall time of
    the IPOPT call (s), ``build_time`` that of building the solver (0 when reused),
    ``solver_reused`` whether the solver came from the cache.
    """

    status: IpoptStatus
    success: bool
    waypoints: FloatArray
    objective: float
    log_det_terminal: float
    max_violation: float
    iterations: int
    solve_time: float
    build_time: float
    solver_reused: bool
    message: str = ""


@dataclass(frozen=True, eq=False)
class InfoObjectiveEvaluation:
    """The objective evaluated in numpy: ``log_det[k] = log det Σ_i(k+1)`` for ``k = 0..F``."""

    log_det: FloatArray
    objective: float
    log_det_terminal: float


# --------------------------------------------------------------------------------------------------
# numpy model (reference implementation of the same equations)
# --------------------------------------------------------------------------------------------------


def _checked_waypoints(problem: InfoRefineProblem, waypoints: Any) -> FloatArray:
    f = problem.horizon
    return _float_array(waypoints, "waypoints", (f, 2), f"({f}, 2) = (F, 2), the free waypoints w(1..F)")


def information_gains(problem: InfoRefineProblem, waypoints: Any, *, smooth: bool = True) -> FloatArray:
    """Per-waypoint scalar information ``vis(k) s(w(k)) / σ(w(k))²`` for ``w(0..F)``, shape (F+1,).

    ``smooth=True`` is the NLP's model (smoothed distance and sigmoid range factor); ``smooth=False``
    the exact camera model (``d = ‖w − μ‖``, ``s = 1`` iff ``d ≤ range``).
    """
    w = np.vstack([problem.x0, _checked_waypoints(problem, waypoints)])
    r2 = np.sum((w - problem.mean) ** 2, axis=1)
    if smooth:
        eta = problem.distance_smoothing
        d = np.sqrt(r2 + eta * eta)
        s = 0.5 * (1.0 + np.tanh((problem.sensing_range - d) / (2.0 * problem.tau)))
    else:
        d = np.sqrt(r2)
        s = (d <= problem.sensing_range).astype(np.float64)
    sigma = problem.sigma0 + problem.kappa * d
    return problem.vis * s / sigma**2


def evaluate_objective(problem: InfoRefineProblem, waypoints: Any, *, smooth: bool = True) -> InfoObjectiveEvaluation:
    """``log det Σ_i(k+1)`` for ``k = 0..F``, their sum ``J`` and the terminal value, in numpy.

    ``Ω(k+1) = Ω(0) + G(k) I₂`` with ``G(k) = Σ_{j≤k} gain(j)`` (:func:`information_gains`), and
    ``log det Σ_i(k+1) = −log((a + G)(c + G) − b²)`` for ``Ω(0) = [[a, b], [b, c]]``.
    """
    gains = information_gains(problem, waypoints, smooth=smooth)
    cumulative = np.cumsum(gains)
    (a, b), (_, c) = problem.prior_information
    log_det = -np.log((a + cumulative) * (c + cumulative) - b * b)
    return InfoObjectiveEvaluation(
        log_det=readonly(log_det), objective=float(np.sum(log_det)), log_det_terminal=float(log_det[-1])
    )


def constraint_violation(problem: InfoRefineProblem, waypoints: Any) -> float:
    """Largest violation (≥ 0) of the NLP's constraints at ``waypoints`` (F, 2).

    Steps ``‖w(k+1) − w(k)‖ − δ_max`` and cells ``A_k w − b_k`` (unit normals) in metres, the terminal
    bound ``log det Σ_i(F+1) − log ε`` (smoothed model) in log units.
    """
    w_free = _checked_waypoints(problem, waypoints)
    w = np.vstack([problem.x0, w_free])
    worst = float(np.max(np.linalg.norm(np.diff(w, axis=0), axis=1) - problem.step_max))
    for k, (a, b) in enumerate(problem.cells):
        if a.shape[0]:
            worst = max(worst, float(np.max(a @ w[k] - b)), float(np.max(a @ w[k + 1] - b)))
    terminal = evaluate_objective(problem, w_free).log_det_terminal - math.log(problem.epsilon)
    return max(0.0, worst, terminal)


# --------------------------------------------------------------------------------------------------
# symbolic model
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _ParameterLayout:
    """The NLP's parameter vector ``p`` as named entries (a ``casadi.tools`` structure).

    Entries: ``info_a, info_b, info_c`` (the prior information ``Ω(0) = [[a, b], [b, c]]``), ``mean``
    (2) and ``x0`` (2), the scalars ``sensing_range, sigma0, kappa, tau, step_max, log_epsilon, eta``,
    ``vis`` (F+1), and per segment ``k = 0..F−1`` the cell ``cell_a[k]`` (M, 2) and ``cell_b[k]`` (M,).
    """

    horizon: int
    cell_rows: int

    def symbols(self) -> Any:
        """A fresh symbolic structure (``struct_symSX``) of this layout; ``.cat`` is ``p``."""
        from casadi.tools import entry, struct_symSX  # imported on first use (import time of the package)

        _entry: Callable[..., Any] = entry  # a named entry of a structure (shape, repeat), typed loosely
        f, m = self.horizon, self.cell_rows
        return struct_symSX([
            _entry("info_a"), _entry("info_b"), _entry("info_c"), _entry("mean", shape=2), _entry("x0", shape=2),
            *(_entry(name) for name in _SCALAR_PARAMETERS),
            _entry("vis", shape=f + 1),
            _entry("cell_a", shape=(m, 2), repeat=f), _entry("cell_b", shape=m, repeat=f),
        ])


_SCALAR_PARAMETERS = ("sensing_range", "sigma0", "kappa", "tau", "step_max", "log_epsilon", "eta")


def _pack_parameters(problem: InfoRefineProblem, symbols: Any) -> FloatArray:
    """The numeric ``p`` of ``problem`` for a solver whose parameter structure is ``symbols``.

    Cells with fewer rows than the structure's are padded with the inactive row ``0·w ≤ 1``.
    """
    values = symbols(0)
    info = problem.prior_information
    values["info_a"], values["info_b"], values["info_c"] = info[0, 0], info[0, 1], info[1, 1]
    values["mean"], values["x0"] = problem.mean, problem.x0
    scalars = (problem.sensing_range, problem.sigma0, problem.kappa, problem.tau, problem.step_max,
               math.log(problem.epsilon), problem.distance_smoothing)
    for name, value in zip(_SCALAR_PARAMETERS, scalars, strict=True):
        values[name] = value
    values["vis"] = problem.vis
    m = symbols["cell_b", 0].shape[0]
    for k, (a, b) in enumerate(problem.cells):
        a_full, b_full = np.zeros((m, 2)), np.ones(m)
        a_full[: a.shape[0]], b_full[: b.shape[0]] = a, b
        values["cell_a", k], values["cell_b", k] = a_full, b_full
    return np.asarray(values.cat, dtype=np.float64).ravel()


@dataclass(frozen=True)
class _SymbolicNLP:
    x: Any  # SX (2F,): w(1..F) row-major
    p: Any  # the parameter structure (struct_symSX); p.cat is the SX vector
    f: Any  # SX scalar objective
    g: Any  # SX constraints, all <= 0
    layout: _ParameterLayout


def _symbolic_nlp(layout: _ParameterLayout) -> _SymbolicNLP:
    """The SX graph of the NLP (objective, constraints ``g ≤ 0``) for one shape."""
    import casadi as ca

    f_h = layout.horizon
    x = ca.SX.sym("w", 2 * f_h)
    p = layout.symbols()
    info_a, info_b, info_c, mean, x0 = p["info_a"], p["info_b"], p["info_c"], p["mean"], p["x0"]
    sensing_range, sigma0, kappa, tau, step_max, log_eps, eta = (p[name] for name in _SCALAR_PARAMETERS)
    vis = p["vis"]

    def waypoint(k: int) -> Any:
        return x0 if k == 0 else x[2 * (k - 1) : 2 * k]

    def cell(k: int) -> tuple[Any, Any]:
        return p["cell_a", k], p["cell_b", k]

    objective: Any = 0
    cumulative: Any = 0
    log_det: Any = 0
    for k in range(f_h + 1):
        diff = waypoint(k) - mean
        d = ca.sqrt(ca.dot(diff, diff) + eta * eta)
        s = 0.5 * (1 + ca.tanh((sensing_range - d) / (2 * tau)))
        sigma = sigma0 + kappa * d
        cumulative = cumulative + vis[k] * s / (sigma * sigma)
        log_det = -ca.log((info_a + cumulative) * (info_c + cumulative) - info_b * info_b)
        objective = objective + log_det

    constraints = []
    for k in range(f_h):
        step = waypoint(k + 1) - waypoint(k)
        constraints.append((ca.dot(step, step) - step_max * step_max) / (2 * step_max))
    for k in range(f_h):
        a, b = cell(k)
        constraints.append(ca.mtimes(a, waypoint(k + 1)) - b)
        if k > 0:
            constraints.append(ca.mtimes(a, waypoint(k)) - b)
    constraints.append(log_det - log_eps)
    return _SymbolicNLP(x=x, p=p, f=objective, g=ca.vertcat(*constraints), layout=layout)


def _n_constraints(layout: _ParameterLayout) -> int:
    return layout.horizon + (2 * layout.horizon - 1) * layout.cell_rows + 1


# --------------------------------------------------------------------------------------------------
# solver cache
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _BuiltSolver:
    solver: Any  # casadi Function (nlpsol)
    layout: _ParameterLayout
    parameters: Any  # the parameter structure the solver was built with
    build_time: float


@dataclass
class InfoRefineSolverCache:
    """Built IPOPT solvers keyed by shape ``(F, cell rows)`` and the solver options.

    The caller owns the cache (there is no module-level instance).  At most ``max_entries`` solvers
    are kept; the least recently used is dropped first.  Not thread-safe: use one cache per thread.
    """

    max_entries: int = 16
    _solvers: OrderedDict[tuple[Any, ...], _BuiltSolver] = field(default_factory=OrderedDict, init=False, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.max_entries, bool) or not isinstance(self.max_entries, int) or self.max_entries < 1:
            raise InfoRefineOptionsError(f"max_entries must be an integer >= 1; got {self.max_entries!r}")

    def __len__(self) -> int:
        return len(self._solvers)

    def __iter__(self) -> Iterator[tuple[Any, ...]]:
        return iter(list(self._solvers))

    def keys(self) -> list[tuple[Any, ...]]:
        """Keys ``(horizon, cell_rows, *options.solver_key())`` of the cached solvers, oldest first."""
        return list(self._solvers)

    def clear(self) -> None:
        """Drop every cached solver."""
        self._solvers.clear()

    def solver_for(self, shape: InfoRefineShape, options: InfoRefineOptions) -> tuple[_BuiltSolver, bool]:
        """The solver of ``shape`` and ``options`` and whether it was reused (built on a miss)."""
        key = (shape.horizon, shape.cell_rows, *options.solver_key())
        built = self._solvers.get(key)
        if built is not None:
            self._solvers.move_to_end(key)
            return built, True
        import casadi as ca

        start = time.perf_counter()
        layout = _ParameterLayout(shape.horizon, shape.cell_rows)
        nlp = _symbolic_nlp(layout)
        solver = ca.nlpsol(
            f"info_refine_F{shape.horizon}_M{shape.cell_rows}",
            "ipopt",
            {"x": nlp.x, "p": nlp.p.cat, "f": nlp.f, "g": nlp.g},
            options.ipopt_options(),
        )
        built = _BuiltSolver(solver=solver, layout=layout, parameters=nlp.p, build_time=time.perf_counter() - start)
        logger.debug("built info_refine solver %s in %.3f s", key[:2], built.build_time)
        self._solvers[key] = built
        while len(self._solvers) > self.max_entries:
            self._solvers.popitem(last=False)
        return built, False


# --------------------------------------------------------------------------------------------------
# public entry points
# --------------------------------------------------------------------------------------------------


def _check_problem(problem: Any) -> InfoRefineProblem:
    if not isinstance(problem, InfoRefineProblem):
        raise InfoRefineProblemError(f"problem must be an InfoRefineProblem; got {type(problem).__name__}")
    return problem


def problem_shape(problem: InfoRefineProblem, options: InfoRefineOptions | None = None) -> InfoRefineShape:
    """The solver shape of ``problem`` under ``options`` (``cell_rows`` padding applied)."""
    problem = _check_problem(problem)
    options = InfoRefineOptions() if options is None else options
    rows = problem.cell_rows
    if options.cell_rows is not None:
        if rows > options.cell_rows:
            raise InfoRefineOptionsError(
                f"option cell_rows = {options.cell_rows} is smaller than the largest cell of the problem "
                f"({rows} half-planes); raise cell_rows or leave it None"
            )
        rows = options.cell_rows
    return InfoRefineShape(horizon=problem.horizon, cell_rows=rows)


def objective_and_gradient(problem: InfoRefineProblem, waypoints: Any) -> tuple[float, FloatArray]:
    """The NLP's (CasADi) objective ``J`` at ``waypoints`` (F, 2) and its gradient ``∂J/∂w(1..F)`` (F, 2)."""
    import casadi as ca

    problem = _check_problem(problem)
    w = _checked_waypoints(problem, waypoints)
    layout = _ParameterLayout(problem.horizon, problem.cell_rows)
    nlp = _symbolic_nlp(layout)
    fun = ca.Function("info_refine_objective", [nlp.x, nlp.p.cat], [nlp.f, ca.gradient(nlp.f, nlp.x)])
    value, grad = fun(w.ravel(), _pack_parameters(problem, nlp.p))
    return float(value), np.asarray(grad, dtype=np.float64).reshape(problem.horizon, 2)


def solve_info_refine(
    problem: InfoRefineProblem,
    options: InfoRefineOptions | None = None,
    cache: InfoRefineSolverCache | None = None,
) -> InfoRefineResult:
    """Solve the refinement NLP of ``problem`` with IPOPT (warm start: the tree path).

    ``cache`` supplies (and keeps) the built solver; without one a solver is built for this call only.
    Never raises on a solver failure: the result then has ``success=False`` and IPOPT's status.
    """
    problem = _check_problem(problem)
    options = InfoRefineOptions() if options is None else options
    if not isinstance(options, InfoRefineOptions):
        raise InfoRefineOptionsError(f"options must be an InfoRefineOptions; got {type(options).__name__}")
    cache = InfoRefineSolverCache(max_entries=1) if cache is None else cache
    shape = problem_shape(problem, options)
    built, reused = cache.solver_for(shape, options)

    p = _pack_parameters(problem, built.parameters)
    x_init = problem.waypoints_init.ravel() if options.warm_start else np.tile(problem.x0, problem.horizon)
    n_g = _n_constraints(built.layout)

    start = time.perf_counter()
    message = ""
    try:
        out = built.solver(x0=x_init, p=p, lbg=-np.inf * np.ones(n_g), ubg=np.zeros(n_g))
        stats = built.solver.stats()
        raw = stats.get("return_status", "unknown")
        status = IpoptStatus.parse(raw)
        if status is IpoptStatus.UNKNOWN:
            message = f"IPOPT returned the status {raw!r}"
        iterations = int(stats.get("iter_count", -1))
        w = np.asarray(out["x"], dtype=np.float64).reshape(problem.horizon, 2)
    except RuntimeError as exc:  # CasADi raises on evaluation errors it cannot recover from
        status, iterations, w = IpoptStatus.CASADI_ERROR, -1, np.full((problem.horizon, 2), np.nan)
        message = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
    solve_time = time.perf_counter() - start

    if np.all(np.isfinite(w)):
        evaluation = evaluate_objective(problem, w)
        objective, terminal = evaluation.objective, evaluation.log_det_terminal
        violation = constraint_violation(problem, w)
    else:
        objective = terminal = violation = math.nan
        message = message or "IPOPT returned a non-finite point"
    success = status in SUCCESS_STATUSES and violation <= options.feasibility_tol
    if status in SUCCESS_STATUSES and not success and not message:
        message = f"converged point violates the constraints by {violation:.3g} > feasibility_tol"
    logger.debug(
        "info_refine F=%d status=%s iter=%d time=%.4f s reused=%s",
        problem.horizon,
        status,
        iterations,
        solve_time,
        reused,
    )
    return InfoRefineResult(
        status=status,
        success=bool(success),
        waypoints=readonly(w),
        objective=float(objective),
        log_det_terminal=float(terminal),
        max_violation=float(violation),
        iterations=iterations,
        solve_time=solve_time,
        build_time=0.0 if reused else built.build_time,
        solver_reused=reused,
        message=message,
    )


__all__ = [
    "KNOWN_LINEAR_SOLVERS",
    "SUCCESS_STATUSES",
    "InfoObjectiveEvaluation",
    "InfoRefineError",
    "InfoRefineOptions",
    "InfoRefineOptionsError",
    "InfoRefineProblem",
    "InfoRefineProblemError",
    "InfoRefineResult",
    "InfoRefineShape",
    "InfoRefineSolverCache",
    "IpoptStatus",
    "constraint_violation",
    "evaluate_objective",
    "information_gains",
    "objective_and_gradient",
    "problem_shape",
    "solve_info_refine",
]
