"""Specification, status and result types of the CBF-QP safety filter (see the package docstring)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Final

import numpy as np

from rip_opt.formulations._qp_names import QpSolverNameError
from rip_opt.formulations._validation import frozen_copy, integer, positive
from rip_opt.formulations.enums import TextEnum
from rip_opt.formulations.errors import RipOptError


class FilterStatus(TextEnum):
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


class CbfQpSolverNameError(CbfQpError, QpSolverNameError):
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
"""The fast path builds its :class:`CbfQpResult` by ``object.__new__`` and filling its ``__dict__`` (a
template of every field, then the fields of its answer): the frozen dataclass's ``__init__`` sets each
field through ``object.__setattr__`` (about 2 µs for twelve fields).  The object is the same frozen
dataclass (equal to one built normally)."""
