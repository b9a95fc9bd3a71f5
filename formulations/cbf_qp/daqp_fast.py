"""The controller's fast path: DAQP's dense active-set solver in two phases, Clarabel as fallback."""

from __future__ import annotations

import itertools
import math
import struct
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any, Final, cast

import daqp
import numpy as np

from rip_opt.formulations.cbf_qp.checks import _violation
from rip_opt.formulations.cbf_qp.clarabel_direct import CbfQpClarabel
from rip_opt.formulations.cbf_qp.rows import (
    _REAL_TYPES,
    _checked_inputs,
    _checked_offsets,
    _most_critical,
    _perf_counter,
    _require_finite,
    barrier_rows,
)
from rip_opt.formulations.cbf_qp.spec import (
    _DAQP_INF,
    _INACTIVE_ROW_RHS,
    DAQP_SETTINGS,
    FAST_PATH_SOLVER_NAME,
    STATUS_OPTIMAL,
    CbfQpResult,
    CbfQpRows,
    CbfQpSpec,
    CbfQpSpecError,
    FilterStatus,
    _frozen,
    _new_object,
)

_NDARRAY: Final = np.ndarray
_FLOAT64: Final = np.dtype(np.float64)  # numpy's one native float64 descriptor (compared by identity)
_pack_2d: Final = struct.Struct("=2d").pack_into  # doubles into a float64 array's memory, no numpy call
_pack_4d: Final = struct.Struct("=4d").pack_into
_subtract: Final = np.subtract
# ndarray.setflags with ``write`` positional (numpy's stubs declare it keyword-only; the keyword call costs twice
# as much): _set_writeable(array, False) makes ``array`` read-only.
_set_writeable: Final = cast("Callable[[np.ndarray, bool], None]", np.ndarray.setflags)
_RESULT_TEMPLATE: Final[dict[str, object]] = {
    "status": STATUS_OPTIMAL, "u": None, "slack": 0.0, "active": True, "solve_time": 0.0,
    "solver": FAST_PATH_SOLVER_NAME, "barrier_values": None, "cbf_margins": None, "reason": "", "n_dropped": 0,
    "iterations": 0, "command_checked": True,
}
"""Every field of a fast-path :class:`CbfQpResult` in declaration order, with the values of an answer checked
against every row (none dropped); :meth:`CbfQpFastPath.solve` copies it into a new result's ``__dict__`` and
sets the fields of its answer (see :data:`~rip_opt.formulations.cbf_qp.spec._new_object`)."""


def _float_inputs(u_nom: Any, psi: Any, h: Any, grad_h: Any) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """``(u_nom, ψ, h, ∇h)`` as float arrays of shapes (2,), (k,), (k, 2) and a float ``ψ`` (finiteness
    is tested later); :func:`_checked_inputs` (which names a bad argument) when they are not that."""
    try:
        u_arr = np.asarray(u_nom, dtype=float)
        h_arr = np.asarray(h, dtype=float)
        g_arr = np.asarray(grad_h, dtype=float)
    except (TypeError, ValueError):
        return _checked_inputs(u_nom, psi, h, grad_h)
    if (u_arr.shape != (2,) or h_arr.ndim != 1 or g_arr.shape != (h_arr.shape[0], 2)
            or not (type(psi) is float or isinstance(psi, _REAL_TYPES))):
        return _checked_inputs(u_nom, psi, h, grad_h)
    return u_arr, float(psi), h_arr, g_arr


class _Workspace:
    """Preallocated arrays of the fast path for ``k`` barrier rows (built once per row count).

    ``A`` (k × 2, row-major), DAQP's bounds ``bl2 = (−v_max, −ω_max, b)`` (``b`` a view of it) and
    ``bu2``, ``J(ψ)`` (``J_flat`` row-major, ``J_buffer`` its memory), the box projection ``u_box``,
    DAQP's linear cost ``f2`` (``f2_buffer`` its memory) and the arrays of phase 2.  The buffers are
    written by :func:`struct.pack_into`, one C call for the entries instead of a numpy call each.  All
    are overwritten by every solve of the owning filter (a filter is not shared between threads).
    """

    __slots__ = ("A", "J", "J_buffer", "J_flat", "b", "bl2", "bl3", "bu2", "bu3", "f2", "f2_buffer", "sense2", "sense3",
                 "u_box")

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
        self.J_buffer = self.J_flat.data
        self.u_box = np.empty(2)
        self.f2 = np.empty(2)
        self.f2_buffer = self.f2.data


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
        self._neg_alpha = np.array(-spec.alpha)  # b = −α h by ndarray.dot, which needs an array
        self._workspaces: dict[int, _Workspace] = {}
        self._v_limit = spec.v_max + spec.residual_tolerance
        self._w_limit = spec.omega_max + spec.residual_tolerance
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

        Input checks: shapes as in :func:`assemble_rows` (float64 arrays and a float ``ψ`` are used as
        they are, anything else goes through :func:`_float_inputs`); finiteness of ``ψ`` and ``u_nom``
        directly, of ``∇h`` and ``h`` through the rows (``A = ∇h J(ψ)`` with ``J`` invertible has a
        non-finite entry whenever ``∇h`` has one, ``b = −α h`` likewise) and the sum of the margins
        ``A u − b`` at the box projection or at DAQP's answer (row ``j``'s margin is finite only if
        ``A_j`` and ``b_j`` are: ``±inf · 0`` is nan), or of the rows themselves before any other use of
        them; only when that test fails are the inputs checked one by one, to name the bad one.
        """
        started = _perf_counter()
        spec = self.spec
        if (type(u_nom) is _NDARRAY and type(h) is _NDARRAY and type(grad_h) is _NDARRAY and type(psi) is float
                and u_nom.dtype is _FLOAT64 and h.dtype is _FLOAT64 and grad_h.dtype is _FLOAT64):
            u_arr, psi_val, h_arr, g_arr = u_nom, psi, h, grad_h
            if u_arr.shape != (2,) or h_arr.ndim != 1 or g_arr.shape != (h_arr.shape[0], 2):
                u_arr, psi_val, h_arr, g_arr = _checked_inputs(u_nom, psi, h, grad_h)  # raises, naming it
        else:
            u_arr, psi_val, h_arr, g_arr = _float_inputs(u_nom, psi, h, grad_h)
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
            _pack_4d(ws.J_buffer, 0, c, -d * s, s, d * c)  # J(ψ) row-major, written as raw doubles
            g_arr.dot(ws.J, A)  # the ndarray method skips np.dot's dispatch (a third of its cost here)
        else:
            A[:] = barrier_rows(g_arr, psi_val, spec.lookahead, off)
        # b = −α h: a product with a 0-d array through ndarray.dot, the ufunc np.multiply costs more; the
        # values are the same products (only an exact zero keeps the sign +0.0)
        h_arr.dot(self._neg_alpha, b)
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
            _subtract(margins, b, margins)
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
            u = ub.copy()
        else:
            # Phase 1: the hard QP in u (module docstring).
            _pack_2d(ws.f2_buffer, 0, self._fv * v0, self._fw * w0)  # f = −2 W u_nom
            try:
                if self._other_settings:
                    x, _, flag, info = daqp.solve(self._H2, ws.f2, A, ws.bu2, ws.bl2, ws.sense2, **self.settings)
                else:
                    x, _, flag, info = daqp.solve(self._H2, ws.f2, A, ws.bu2, ws.bl2, ws.sense2,
                                                  primal_tol=self._primal_tol)
            # any solver error falls back, never propagates (docs/concepts/reactive-control.md#safety-filter)
            except Exception as exc:
                return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started,
                                           f"DAQP raised {type(exc).__name__}: {exc}", (u_nom, psi, h, grad_h))
            iterations = int(info["iterations"])
            # Σ_j λ_j of the barrier rows (DAQP's lower-bound multipliers are ≤ 0), in plain floats.
            lam = info["lam"].tolist()
            if flag == 1 and lam[0] + lam[1] - sum(lam) <= spec.slack_penalty:
                u = x if type(x) is _NDARRAY and x.dtype is _FLOAT64 else np.asarray(x, dtype=float)
                slack, status = 0.0, STATUS_OPTIMAL
            else:
                _require_finite(A, b, (u_nom, psi, h, grad_h))
                u, slack, status, iterations, note = self._phase2(ws, iterations)
                if note:
                    return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started, f"DAQP {note}")
            margins = A.dot(u)  # the answer is checked on its own margins A u − b
            _subtract(margins, b, margins)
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
        # The command check: checks._violation, whose every test passes when this zero-slack form does
        # (|v| ≤ v_max + τ and |ω| ≤ ω_max + τ, false for nan and ±inf; min_j (A u − b)_j ≥ −τ;
        # J(u, 0) ≤ J(0, 0) + τ (1 + J(0, 0))); else (or with s ≠ 0) _violation decides and names the fault.
        wv, ww, rtol = spec.weight_v, spec.weight_omega, spec.residual_tolerance
        dv, dw = v - v0, w - w0
        brake = wv * v0 * v0 + ww * w0 * w0
        if not (slack == 0.0 and abs(v) <= self._v_limit and abs(w) <= self._w_limit and worst >= -rtol
                and wv * dv * dv + ww * dw * dw <= brake + rtol * (1.0 + brake)):
            violation, worst = _violation(spec, v, w, slack, worst, b, v0, w0)
            if violation:
                return self._from_clarabel(A, b, u_arr, h_arr, n_dropped, started,
                                           f"DAQP answer rejected ({violation})")
        _set_writeable(u, False)
        _set_writeable(margins, False)
        h_copy = h_arr.copy()
        _set_writeable(h_copy, False)
        result: CbfQpResult = _new_object(CbfQpResult)
        fields = result.__dict__
        fields.update(_RESULT_TEMPLATE)  # then the fields of this answer
        fields["status"], fields["u"], fields["slack"], fields["barrier_values"] = status, u, slack, h_copy
        fields["active"] = abs(dv) > tol or abs(dw) > tol or worst <= tol
        fields["cbf_margins"], fields["iterations"] = margins, iterations
        if n_dropped:
            fields["n_dropped"], fields["command_checked"] = n_dropped, False
        fields["solve_time"] = _perf_counter() - started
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
        # any solver error falls back, never propagates (docs/concepts/reactive-control.md#safety-filter)
        except Exception as exc:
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
