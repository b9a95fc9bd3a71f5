"""The input-check vocabulary of rip_opt: finite arrays of a given shape, real numbers, integers,
table numbers, and :func:`show`, the one rendering of a bad value in a message.

The formulations, the parameter tables (:mod:`rip_opt.params`) and the scenario reader
(:mod:`rip_opt.world.scenario_reader`) all read these, which is why they live in
``rip_opt.formulations`` (the package the others may import; it imports nothing of them).  Each check
raises the caller's own exception type (``error``, a subclass of ``ValueError``) with a message that
names the input, what it must be and what it got.  numpy only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def clip(text: str, limit: int = 80) -> str:
    """``text`` cut to ``limit`` characters (an ellipsis marks the cut)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def show(value: Any, limit: int = 80) -> str:
    """A short plain rendering of ``value`` for a message (numpy scalars as plain numbers)."""
    item = getattr(value, "item", None)
    if callable(item) and getattr(value, "shape", None) == ():
        value = item()
    return clip(repr(value), limit)


def table_number(value: Any, where: str, error: type[ValueError], *, limit: float = math.inf,
                 positive: bool = False, numpy_scalars: bool = True) -> float:
    """A number read from a table (TOML, a mapping) at ``where``, as a finite float.

    Booleans are refused; numpy scalars are accepted when ``numpy_scalars``; an integer too large for a
    float, a non-finite value, ``|value| > limit`` and (with ``positive``) ``value <= 0`` are refused.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error(f"{where}: expected a number, got {show(value)}")
    if not numpy_scalars and not isinstance(value, (int, float)):
        raise error(f"{where}: expected a number, got {show(value)}")
    try:
        out = float(value)
    except OverflowError:
        bound = f" (at most {limit:g} in magnitude)" if math.isfinite(limit) else ""
        raise error(f"{where}: {len(str(abs(int(value))))}-digit integer is too large{bound}") from None
    if not math.isfinite(out):
        raise error(f"{where}: must be finite, got {show(value)}")
    if abs(out) > limit:
        raise error(f"{where}: {out:g} is too large (at most {limit:g} in magnitude)")
    if positive and out <= 0:
        raise error(f"{where}: must be positive, got {out}")
    return out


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


__all__ = ["clip", "finite_array", "frozen_copy", "integer", "positive", "readonly", "real_number", "show",
           "table_number"]
