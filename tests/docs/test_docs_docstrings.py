"""Every public name has a docstring that documents its parameters (the API reference is built from them).

Public names: ``rip_opt.__all__`` (what ``rip_opt/__init__.py`` re-exports) and ``rip_opt.viz.__all__``.
Functions need numpydoc ``Parameters`` (every parameter of the signature, ``*args``/``**kwargs`` by
their starred names) and ``Returns`` (unless they return None) sections.  Classes (values and
services) must document every constructor parameter, in a ``Parameters``/``Attributes`` section or as
a ``name`` literal in the class docstring (the prose style the parameter tables use).  The checker is
itself tested on a function and a class that break each rule.
"""

from __future__ import annotations

import enum
import inspect
import re
from collections.abc import Callable

import pytest

import rip_opt
import rip_opt.viz

SECTION = re.compile(r"^(?P<title>[A-Z][A-Za-z ]+)\n-{3,}$", re.M)


def sections(doc: str) -> dict[str, str]:
    """numpydoc sections of ``doc``: title → body."""
    doc = inspect.cleandoc(doc)
    marks = list(SECTION.finditer(doc))
    return {m.group("title"): doc[m.end():(marks[k + 1].start() if k + 1 < len(marks) else len(doc))]
            for k, m in enumerate(marks)}


def listed(body: str) -> set[str]:
    """Names at the start of unindented ``name : type`` (or ``a, b : type``) lines of a section."""
    names: set[str] = set()
    for line in body.splitlines():
        if not line or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0] if " : " in line else line.strip()
        for name in head.split(","):
            names.add(name.strip())
    return names


def _parameters(obj: Callable[..., object]) -> list[str]:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return []
    out = []
    for name, p in signature.parameters.items():
        if name in ("self", "cls"):
            continue
        prefix = {inspect.Parameter.VAR_POSITIONAL: "*", inspect.Parameter.VAR_KEYWORD: "**"}.get(p.kind, "")
        out.append(prefix + name)
    return out


def problems(obj: object) -> list[str]:
    """What is missing from the docstring of ``obj`` (empty list: nothing)."""
    doc = obj.__doc__ if isinstance(obj, type) else inspect.getdoc(obj)
    if not doc or not doc.strip():
        return ["no docstring"]
    if isinstance(obj, type):
        if issubclass(obj, (BaseException, enum.Enum)):
            return []
        parts = sections(doc)
        documented = listed(parts.get("Parameters", "")) | listed(parts.get("Attributes", ""))
        literals = " ".join(re.findall(r"``(.+?)``", doc, re.S))
        missing = [p for p in _parameters(obj) if p.lstrip("*") not in documented
                   and not re.search(rf"\b{re.escape(p.lstrip('*'))}\b", literals)]
        return [f"constructor parameter {p} not documented" for p in missing]
    if not callable(obj):
        return []
    parts = sections(doc)
    out = []
    params = _parameters(obj)  # type: ignore[arg-type]
    if params and "Parameters" not in parts:
        out.append("no Parameters section")
    documented = listed(parts.get("Parameters", ""))
    out += [f"parameter {p} not in Parameters" for p in params if p not in documented]
    returns = inspect.signature(obj).return_annotation  # type: ignore[arg-type]
    if returns not in (None, "None", inspect.Signature.empty) and not ({"Returns", "Yields"} & set(parts)):
        out.append("no Returns section")
    return out


PUBLIC = sorted({f"rip_opt.{n}" for n in rip_opt.__all__} | {f"rip_opt.viz.{n}" for n in rip_opt.viz.__all__})


def _resolve(dotted: str) -> object:
    module, name = dotted.rsplit(".", 1)
    return getattr(rip_opt.viz if module == "rip_opt.viz" else rip_opt, name)


@pytest.mark.parametrize("dotted", PUBLIC)
def test_public_name_is_documented(dotted: str) -> None:
    assert problems(_resolve(dotted)) == [], dotted


def test_checker_catches_what_is_missing() -> None:
    def bare(a: int, b: int = 0) -> int:
        return a + b

    def half(a: int, *rest: int, **options: int) -> int:
        """Add.

        Parameters
        ----------
        a : int
            First.
        *rest : int
            More.
        """
        return a

    class Value:
        """A value with ``x`` documented and y not."""

        def __init__(self, x: float, y: float) -> None:
            self.x, self.y = x, y

    def complete(a: int, b: int = 0) -> int:
        """Add.

        Parameters
        ----------
        a, b : int
            The terms.

        Returns
        -------
        int
            The sum.
        """
        return a + b

    assert problems(bare) == ["no docstring"]
    assert problems(half) == ["parameter **options not in Parameters", "no Returns section"]
    assert problems(Value) == ["constructor parameter y not documented"]
    assert problems(complete) == []
