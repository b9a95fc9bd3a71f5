"""The reference formulation: one DPP cvxpy problem, solved by any installed cvxpy solver that accepts it."""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rip_opt.formulations._qp_names import CVXPY_PREFIX
from rip_opt.formulations.cbf_qp.checks import _brake_result, _result_from_solution, _usable_solution
from rip_opt.formulations.cbf_qp.daqp_fast import CbfQpFastPath
from rip_opt.formulations.cbf_qp.rows import assemble_rows
from rip_opt.formulations.cbf_qp.spec import (
    CLARABEL_SETTINGS,
    CbfQpResult,
    CbfQpRows,
    CbfQpSolverNameError,
    CbfQpSpec,
    CbfQpSpecError,
    FilterStatus,
)

if TYPE_CHECKING:  # cvxpy is imported only when the reference formulation is built
    import cvxpy as cp

logger = logging.getLogger(__name__)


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
    cvxpy solver that accepts the QP, in cvxpy's own names (``"CLARABEL"`` by default: Clarabel
    *through cvxpy*); the registry's spelling of this backend, ``"CVXPY:<solver>"``
    (:mod:`rip_opt.formulations.qp_solvers`, where a bare ``"CLARABEL"`` means Clarabel called
    directly), is accepted too, and names are case-insensitive.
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
        name = solver.strip().upper()
        if name.startswith(CVXPY_PREFIX):
            name = name[len(CVXPY_PREFIX):].strip()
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
        # any solver error must brake, never propagate (docs/concepts/reactive-control.md#safety-filter)
        except Exception as exc:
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
