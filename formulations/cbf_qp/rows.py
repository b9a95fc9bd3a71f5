"""Slot data: barrier rows ``A u ≥ b`` from barrier values and gradients, checked inputs, the kept rows."""

from __future__ import annotations

import logging
import math
import time
from typing import Any, Final

import numpy as np

from rip_opt.formulations._validation import finite_array
from rip_opt.formulations.cbf_qp.spec import (
    _INACTIVE_ROW_RHS,
    CbfQpInputError,
    CbfQpRows,
    CbfQpSpec,
    _frozen,
    lookahead_jacobian,
)

logger = logging.getLogger(__name__)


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
        return np.asarray(grad).dot(lookahead_jacobian(psi, lookahead))  # matmul's BLAS call, less dispatch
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
