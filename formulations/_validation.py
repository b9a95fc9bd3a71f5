"""Input checks shared by the formulations: finite arrays of a given shape, real numbers, integers.

Each check raises the caller's own exception type (``error``, a subclass of ``ValueError``) with a
message that names the input, what it must be and what it got.  numpy only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def readonly(array: FloatArray) -> FloatArray:
    """``array`` itself, made read-only."""
    array.setflags(write=False)
    return array


def frozen_copy(value: Any) -> FloatArray:
    """A read-only float copy of ``value``."""
    return readonly(np.array(value, dtype=np.float64, copy=True))


def finite_array(value: Any, name: str, shape: tuple[int | None, ...], error: type[ValueError],
                 hint: str | None = None) -> FloatArray:
    """``value`` as a new finite float array of ``shape`` (``None`` = any length).

    ``hint`` describes the shape in the message (default: the shape with ``k`` for a free length).
    """
    hint = hint or "(" + ", ".join("k" if n is None else str(n) for n in shape) + ("," if len(shape) == 1 else "") + ")"
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise error(f"{name} must be a numeric array {hint}; got {value!r}") from exc
    if array.ndim != len(shape) or any(want is not None and got != want
                                       for got, want in zip(array.shape, shape, strict=False)):
        raise error(f"{name} must have shape {hint}; got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise error(f"{name} must be finite; it holds NaN or inf: {array!r}")
    return array


def real_number(value: Any, name: str, error: type[ValueError]) -> float:
    """``value`` as a float; booleans and non-numbers are rejected."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error(f"{name} must be a real number; got {value!r}")
    return float(value)


def positive(value: Any, name: str, error: type[ValueError], *, allow_zero: bool = False) -> float:
    """``value`` as a finite float ``> 0`` (``≥ 0`` with ``allow_zero``)."""
    out = real_number(value, name, error)
    if not math.isfinite(out) or out < 0.0 or (out == 0.0 and not allow_zero):
        need = "non-negative" if allow_zero else "positive"
        raise error(f"{name} must be a finite {need} number; got {value!r}")
    return out


def integer(value: Any, name: str, error: type[ValueError], low: int, high: int | None = None) -> int:
    """``value`` as an int in ``low..high`` (no upper bound when ``high`` is None); booleans are rejected."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise error(f"{name} must be an integer; got {value!r}")
    if value < low or (high is not None and value > high):
        span = f">= {low}" if high is None else f"in {low}..{high}"
        raise error(f"{name} must be {span}; got {value}")
    return int(value)


__all__ = ["finite_array", "frozen_copy", "integer", "positive", "readonly", "real_number"]
