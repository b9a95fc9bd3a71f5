"""Clarabel called directly on the QP in its standard form (no cvxpy): the fast path's fallback."""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rip_opt.formulations.cbf_qp.checks import _brake_result, _result_from_solution, _usable_solution
from rip_opt.formulations.cbf_qp.rows import assemble_rows
from rip_opt.formulations.cbf_qp.spec import (
    CLARABEL_SETTINGS,
    CLARABEL_SOLVER_NAME,
    CbfQpResult,
    CbfQpRows,
    CbfQpSpec,
    CbfQpSpecError,
    FilterStatus,
)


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
        # any solver error must brake, never propagate (docs/concepts/reactive-control.md#safety-filter)
        except Exception as exc:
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
