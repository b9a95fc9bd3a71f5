"""The two names the backends themselves need from the solver registry (:mod:`rip_opt.formulations.qp_solvers`,
which re-exports them and owns the rest): kept apart so that the backends do not import the registry
that imports them."""

from __future__ import annotations

from typing import Final

from rip_opt.formulations.errors import RipOptError

__all__ = ["CVXPY_PREFIX", "QpSolverNameError"]


class QpSolverNameError(RipOptError, ValueError):
    """A QP solver name is not a registered backend or an installed cvxpy solver; the message starts
    with the name (callers prefix what it names, e.g. ``qp_solver``) and lists the allowed names."""


CVXPY_PREFIX: Final = "CVXPY:"
"""Prefix of the names that select the cvxpy reference formulation with a given cvxpy solver."""
