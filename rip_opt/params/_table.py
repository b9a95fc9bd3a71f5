"""Building a parameter dataclass from a TOML table, with strict key and type checks."""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from rip_opt.errors import ParameterError
from rip_opt.formulations._validation import show as _show
from rip_opt.formulations._validation import table_number

T = TypeVar("T")

#: Largest magnitude of an integer parameter (iteration budgets, counts, seeds): 2³¹ − 1.
MAX_INT = 2**31 - 1


def table_keys(cls: type) -> tuple[str, ...]:
    """Names of the fields a parameter dataclass accepts."""
    return tuple(f.name for f in dataclasses.fields(cls))


def _coerce(value: Any, annotation: Any, where: str) -> Any:
    origin = typing.get_origin(annotation)
    if annotation is float:
        return table_number(value, where, ParameterError, numpy_scalars=False)
    if annotation is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParameterError(f"{where}: expected an integer, got {_show(value)}")
        if abs(value) > MAX_INT:
            raise ParameterError(f"{where}: {_show(value)} is too large (at most {MAX_INT:,} in magnitude)")
        return int(value)
    if annotation is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{where}: expected true or false, got {_show(value)}")
        return value
    if annotation is str:
        if not isinstance(value, str):
            raise ParameterError(f"{where}: expected a string, got {_show(value)}")
        return value
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, where)
            except ParameterError as exc:
                errors.append(str(exc))
        raise ParameterError(errors[0] if errors else f"{where}: invalid value {_show(value)}")
    if origin is tuple:
        args = typing.get_args(annotation)
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{where}: expected a list, got {_show(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{where}[{k}]") for k, v in enumerate(value))
        if len(args) != len(value):
            raise ParameterError(f"{where}: expected {len(args)} entries, got {len(value)}")
        return tuple(_coerce(v, a, f"{where}[{k}]") for k, (v, a) in enumerate(zip(value, args, strict=True)))
    return value


def from_table(cls: type[T], table: Mapping[str, Any] | None, where: str) -> T:
    """Build the frozen dataclass ``cls`` from ``table``.

    Unknown keys and wrongly typed values raise :class:`ParameterError` naming ``where.key``; keys
    that are absent take the dataclass default.  The dataclass's own ``__post_init__`` validates
    ranges.
    """
    if table is not None and not isinstance(table, Mapping):
        raise ParameterError(f"{where}: expected a table of {where} keys, got {_show(table)}")
    table = dict(table or {})
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(str(k) for k in set(table) - known)
    if unknown:
        names = _show(", ".join(unknown), 200).strip("'\"")
        raise ParameterError(f"{where}: unknown key(s) {names}; allowed keys are {', '.join(sorted(known))}")
    kwargs = {key: _coerce(value, hints[key], f"{where}.{key}") for key, value in table.items()}
    try:
        return cls(**kwargs)
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from exc
    except ArithmeticError as exc:  # e.g. a product of two huge values overflowing in a range check
        raise ParameterError(f"{where}: values out of range ({exc})") from None
