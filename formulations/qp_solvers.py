"""The QP backends of the CBF-QP safety filter: one registry of their names and what each means.

Every place that takes a solver name — the ``[controller] qp_solver`` parameter, the reactive
controller's filter factory, the benchmarks, the documentation — reads this module (the pattern of
qpsolvers' ``available_solvers`` / ``solve_function``).

Names and their meaning
    ``DAQP``
        :class:`~rip_opt.formulations.cbf_qp.CbfQpFastPath`: DAQP's dense active-set solver in two
        phases, Clarabel (called directly) as fallback.  The controller's default.
    ``CLARABEL``
        :class:`~rip_opt.formulations.cbf_qp.CbfQpClarabel`: Clarabel called directly on the QP in its
        standard form; no cvxpy.
    ``CVXPY:<solver>``
        :class:`~rip_opt.formulations.cbf_qp.CbfQpFilter`: the cvxpy reference formulation solved by the
        installed cvxpy solver ``<solver>`` (``CVXPY:OSQP``, ``CVXPY:CLARABEL`` for Clarabel through
        cvxpy, …).  A bare cvxpy solver name that is not one of the two above (``OSQP``, ``SCS``) means
        the same: ``OSQP`` is ``CVXPY:OSQP``.

Case rule
    Names are case-insensitive (``"daqp"``, ``"cvxpy:osqp"`` and ``"Osqp"`` are accepted); the
    canonical spelling, which :func:`canonical_solver_name` returns, is upper case.

This module is light: it imports neither cvxpy (only to list or check a ``CVXPY:`` name) nor the
filter classes (only :func:`make_filter` loads them).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Final

from rip_opt.formulations._qp_names import CVXPY_PREFIX, QpSolverNameError

if TYPE_CHECKING:
    from rip_opt.formulations.cbf_qp import CbfQpClarabel, CbfQpFastPath, CbfQpFilter, CbfQpSpec

__all__ = [
    "BUILTIN_BACKENDS",
    "CVXPY_PREFIX",
    "DEFAULT_SOLVER",
    "QpBackend",
    "QpSolverNameError",
    "available_solvers",
    "canonical_solver_name",
    "check_solver_name",
    "cvxpy_solver_of",
    "make_filter",
]


@dataclass(frozen=True)
class QpBackend:
    """A registered backend: its canonical ``name``, the filter class it builds (``filter_class``, a
    name in :mod:`rip_opt.formulations.cbf_qp`), whether it needs cvxpy, and a one-line ``summary``."""

    name: str
    filter_class: str
    needs_cvxpy: bool
    summary: str


DEFAULT_SOLVER: Final = "DAQP"
"""The controller's default backend."""

BUILTIN_BACKENDS: Final[Mapping[str, QpBackend]] = MappingProxyType({
    "DAQP": QpBackend("DAQP", "CbfQpFastPath", False,
                      "DAQP dense active set in two phases, Clarabel (direct) as fallback"),
    "CLARABEL": QpBackend("CLARABEL", "CbfQpClarabel", False,
                          "Clarabel called directly on the QP in standard form (no cvxpy)"),
})
"""The backends that need no cvxpy, by canonical name."""

_CVXPY_BACKEND: Final = QpBackend(CVXPY_PREFIX + "<solver>", "CbfQpFilter", True,
                                  "the cvxpy reference formulation solved by the named cvxpy solver")


def canonical_solver_name(name: object) -> str:
    """The canonical (upper-case) spelling of ``name``: ``DAQP``, ``CLARABEL`` or ``CVXPY:<SOLVER>``.

    Applies the case rule and maps a bare cvxpy solver name to its ``CVXPY:`` form; it does not check
    that a cvxpy solver is installed (:func:`check_solver_name` does).

    Raises
    ------
    QpSolverNameError
        ``name`` is not a non-empty string, or ``CVXPY:`` names no solver.
    """
    if not isinstance(name, str) or not name.strip():
        raise QpSolverNameError(f"must be a solver name such as 'DAQP', got {name!r}")
    upper = name.strip().upper()
    if upper in BUILTIN_BACKENDS:
        return upper
    solver = upper[len(CVXPY_PREFIX):].strip() if upper.startswith(CVXPY_PREFIX) else upper
    if not solver:
        raise QpSolverNameError(f"{name!r} names no cvxpy solver; write e.g. 'CVXPY:OSQP'")
    return CVXPY_PREFIX + solver


def cvxpy_solver_of(name: str) -> str | None:
    """The cvxpy solver a canonical or user spelling selects (``"OSQP"`` for ``"cvxpy:osqp"``), or
    ``None`` for a backend that does not use cvxpy."""
    canonical = canonical_solver_name(name)
    return canonical[len(CVXPY_PREFIX):] if canonical.startswith(CVXPY_PREFIX) else None


def _installed_cvxpy_solvers() -> list[str]:
    try:
        import cvxpy
    except ImportError:  # pragma: no cover - cvxpy is a dependency
        return []
    return [str(s).upper() for s in cvxpy.installed_solvers()]


@functools.lru_cache(maxsize=1)
def _qp_capable_cvxpy_solvers() -> tuple[str, ...]:
    if not _installed_cvxpy_solvers():  # pragma: no cover - cvxpy is a dependency
        return ()
    from rip_opt.formulations.cbf_qp.cvxpy_reference import qp_capable_solvers

    return tuple(str(s).upper() for s in qp_capable_solvers())


def available_solvers() -> list[str]:
    """Every name a caller may use here, canonical: the built-in backends, then ``CVXPY:<solver>``
    for each installed cvxpy solver that accepts the filter's QP (found once per process by
    compiling the QP for each; this loads cvxpy)."""
    return [*BUILTIN_BACKENDS, *(CVXPY_PREFIX + s for s in _qp_capable_cvxpy_solvers())]


def check_solver_name(name: object) -> QpBackend:
    """The backend ``name`` selects, after checking that it can be built here.

    Raises
    ------
    QpSolverNameError
        ``name`` is malformed, or it selects a cvxpy solver that is not installed or cannot take the
        filter's QP; the message lists :func:`available_solvers`.
    """
    canonical = canonical_solver_name(name)
    if canonical in BUILTIN_BACKENDS:
        return BUILTIN_BACKENDS[canonical]
    solver = canonical[len(CVXPY_PREFIX):]
    if solver not in _qp_capable_cvxpy_solvers():
        raise QpSolverNameError(
            f"{name!r} is not available; allowed: {', '.join(available_solvers())}")
    return QpBackend(canonical, _CVXPY_BACKEND.filter_class, True, _CVXPY_BACKEND.summary)


def make_filter(spec: CbfQpSpec, name: str = DEFAULT_SOLVER) -> CbfQpFastPath | CbfQpClarabel | CbfQpFilter:
    """Build the safety filter ``name`` selects for ``spec`` (the one factory behind every name).

    Raises
    ------
    QpSolverNameError
        As :func:`check_solver_name`.
    """
    backend = check_solver_name(name)
    from rip_opt.formulations import cbf_qp

    if backend.filter_class == "CbfQpFastPath":
        return cbf_qp.CbfQpFastPath(spec)
    if backend.filter_class == "CbfQpClarabel":
        return cbf_qp.CbfQpClarabel(spec)
    return cbf_qp.CbfQpFilter(spec, backend.name)
