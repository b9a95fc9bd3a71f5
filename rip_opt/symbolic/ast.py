"""Abstract syntax of LTL formulas: frozen, hashable nodes, printing, and negation normal form.

Nodes compare structurally, so equal subformulas are equal keys (the translator uses subformulas
as automaton states).  ``str(node)`` prints text that :func:`rip_opt.symbolic.parser.parse_ltl`
reads back to an equal node: binary operators are parenthesised whenever they are nested.

Negation normal form (:func:`to_nnf`) pushes ``!`` down to atoms with the dualities

    !(a & b) = !a | !b,   !X a = X !a,   !F a = G !a,   !(a U b) = !a R !b,   !(a R b) = !a U !b,

and removes ``->`` and ``<->`` (``a -> b = !a | b``; ``a <-> b = (a & b) | (!a & !b)``).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class Formula:
    """Base class of every LTL node."""

    def __str__(self) -> str:
        return format_formula(self)

    def children(self) -> tuple[Formula, ...]:
        """The direct subformulas, left to right."""
        return ()


@dataclass(frozen=True)
class TrueConst(Formula):
    """The constant ``true``."""


@dataclass(frozen=True)
class FalseConst(Formula):
    """The constant ``false``."""


@dataclass(frozen=True)
class Atom(Formula):
    """An atomic proposition; ``name`` is its atom string (``a``, ``grasp(m1)``, ``release(m1, l1)``)."""

    name: str


@dataclass(frozen=True)
class Unary(Formula):
    """A unary operator applied to ``operand``."""

    operand: Formula
    symbol: ClassVar[str] = "?"

    def children(self) -> tuple[Formula, ...]:
        return (self.operand,)


@dataclass(frozen=True)
class Not(Unary):
    """Negation ``!operand``."""

    symbol: ClassVar[str] = "!"


@dataclass(frozen=True)
class Next(Unary):
    """Next ``X operand``: the operand holds at the next position."""

    symbol: ClassVar[str] = "X"


@dataclass(frozen=True)
class Finally(Unary):
    """Eventually ``F operand`` (= ``true U operand``)."""

    symbol: ClassVar[str] = "F"


@dataclass(frozen=True)
class Globally(Unary):
    """Always ``G operand`` (= ``false R operand``)."""

    symbol: ClassVar[str] = "G"


@dataclass(frozen=True)
class Binary(Formula):
    """A binary operator applied to ``left`` and ``right``."""

    left: Formula
    right: Formula
    symbol: ClassVar[str] = "?"

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True)
class And(Binary):
    """Conjunction ``left & right``."""

    symbol: ClassVar[str] = "&"


@dataclass(frozen=True)
class Or(Binary):
    """Disjunction ``left | right``."""

    symbol: ClassVar[str] = "|"


@dataclass(frozen=True)
class Implies(Binary):
    """Implication ``left -> right``."""

    symbol: ClassVar[str] = "->"


@dataclass(frozen=True)
class Iff(Binary):
    """Equivalence ``left <-> right``."""

    symbol: ClassVar[str] = "<->"


@dataclass(frozen=True)
class Until(Binary):
    """Strong until ``left U right``: right eventually holds, left holds at every position before."""

    symbol: ClassVar[str] = "U"


@dataclass(frozen=True)
class Release(Binary):
    """Release ``left R right``: right holds up to and including the first position where left holds."""

    symbol: ClassVar[str] = "R"


TRUE = TrueConst()
FALSE = FalseConst()


def format_formula(node: Formula) -> str:
    """Text of ``node`` that parses back to an equal node (binary operators parenthesised when nested)."""
    return _format(node, top=True)


def _format(node: Formula, top: bool) -> str:
    if isinstance(node, TrueConst):
        return "true"
    if isinstance(node, FalseConst):
        return "false"
    if isinstance(node, Atom):
        return node.name
    if isinstance(node, Not):
        return "!" + _format(node.operand, top=False)
    if isinstance(node, Unary):
        return f"{node.symbol} {_format(node.operand, top=False)}"
    if isinstance(node, Binary):
        text = f"{_format(node.left, top=False)} {node.symbol} {_format(node.right, top=False)}"
        return text if top else f"({text})"
    raise TypeError(f"not an LTL formula node: {node!r}")


def subformulas(node: Formula) -> Iterator[Formula]:
    """Every subformula of ``node`` (pre-order, with repetitions)."""
    stack = [node]
    while stack:
        current = stack.pop()
        yield current
        stack.extend(reversed(current.children()))


def atoms_of(node: Formula) -> frozenset[str]:
    """The atom strings occurring in ``node``."""
    return frozenset(sub.name for sub in subformulas(node) if isinstance(sub, Atom))


def uses_next(node: Formula) -> bool:
    """Whether ``node`` contains the next operator ``X``."""
    return any(isinstance(sub, Next) for sub in subformulas(node))


def depth(node: Formula) -> int:
    """Height of the syntax tree (an atom has depth 0)."""
    kids = node.children()
    return 0 if not kids else 1 + max(depth(kid) for kid in kids)


def to_nnf(node: Formula) -> Formula:
    """Negation normal form: ``!`` only on atoms, no ``->`` or ``<->``, constants folded.

    The result uses only ``true``, ``false``, atoms, negated atoms, ``&``, ``|``, ``X``, ``F``, ``G``,
    ``U`` and ``R``; it is equivalent to ``node`` on every infinite word.
    """
    return _nnf(node, negate=False)


def _nnf(node: Formula, negate: bool) -> Formula:
    if isinstance(node, TrueConst):
        return FALSE if negate else TRUE
    if isinstance(node, FalseConst):
        return TRUE if negate else FALSE
    if isinstance(node, Atom):
        return Not(node) if negate else node
    if isinstance(node, Not):
        return _nnf(node.operand, not negate)
    if isinstance(node, Next):
        return make_next(_nnf(node.operand, negate))
    if isinstance(node, Finally):
        inner = _nnf(node.operand, negate)
        return make_globally(inner) if negate else make_finally(inner)
    if isinstance(node, Globally):
        inner = _nnf(node.operand, negate)
        return make_finally(inner) if negate else make_globally(inner)
    if isinstance(node, And):
        left, right = _nnf(node.left, negate), _nnf(node.right, negate)
        return make_or(left, right) if negate else make_and(left, right)
    if isinstance(node, Or):
        left, right = _nnf(node.left, negate), _nnf(node.right, negate)
        return make_and(left, right) if negate else make_or(left, right)
    if isinstance(node, Implies):
        return _nnf(Or(Not(node.left), node.right), negate)
    if isinstance(node, Iff):
        both = And(node.left, node.right)
        neither = And(Not(node.left), Not(node.right))
        return _nnf(Or(both, neither), negate)
    if isinstance(node, Until):
        left, right = _nnf(node.left, negate), _nnf(node.right, negate)
        return make_release(left, right) if negate else make_until(left, right)
    if isinstance(node, Release):
        left, right = _nnf(node.left, negate), _nnf(node.right, negate)
        return make_until(left, right) if negate else make_release(left, right)
    raise TypeError(f"not an LTL formula node: {node!r}")


# Smart constructors used by the NNF: they fold constants and a few idempotent patterns, all of
# them equivalences of LTL (so the translation stays exact).


def make_and(left: Formula, right: Formula) -> Formula:
    """``left & right`` with ``true``/``false`` folded and ``a & a = a``."""
    if isinstance(left, FalseConst) or isinstance(right, FalseConst):
        return FALSE
    if isinstance(left, TrueConst):
        return right
    if isinstance(right, TrueConst) or left == right:
        return left
    return And(left, right)


def make_or(left: Formula, right: Formula) -> Formula:
    """``left | right`` with ``true``/``false`` folded and ``a | a = a``."""
    if isinstance(left, TrueConst) or isinstance(right, TrueConst):
        return TRUE
    if isinstance(left, FalseConst):
        return right
    if isinstance(right, FalseConst) or left == right:
        return left
    return Or(left, right)


def make_next(operand: Formula) -> Formula:
    """``X operand`` with ``X true = true`` and ``X false = false``."""
    if isinstance(operand, (TrueConst, FalseConst)):
        return operand
    return Next(operand)


def make_finally(operand: Formula) -> Formula:
    """``F operand`` with ``F F a = F a``, ``F G F a = G F a`` and constants folded."""
    if isinstance(operand, (TrueConst, FalseConst, Finally)):
        return operand
    if isinstance(operand, Globally) and isinstance(operand.operand, Finally):
        return operand
    if isinstance(operand, Until):
        return make_finally(operand.right)
    return Finally(operand)


def make_globally(operand: Formula) -> Formula:
    """``G operand`` with ``G G a = G a``, ``G F G a = F G a`` and constants folded."""
    if isinstance(operand, (TrueConst, FalseConst, Globally)):
        return operand
    if isinstance(operand, Finally) and isinstance(operand.operand, Globally):
        return operand
    if isinstance(operand, Release):
        return make_globally(operand.right)
    return Globally(operand)


def make_until(left: Formula, right: Formula) -> Formula:
    """``left U right`` with ``true U b = F b``, ``a U true = true``, ``false U b = b``, ``a U a = a``."""
    if isinstance(right, (TrueConst, FalseConst)) or isinstance(left, FalseConst) or left == right:
        return right
    if isinstance(left, TrueConst):
        return make_finally(right)
    return Until(left, right)


def make_release(left: Formula, right: Formula) -> Formula:
    """``left R right`` with ``false R b = G b``, ``a R false = false``, ``true R b = b``, ``a R a = a``."""
    if isinstance(right, (TrueConst, FalseConst)) or isinstance(left, TrueConst) or left == right:
        return right
    if isinstance(left, FalseConst):
        return make_globally(right)
    return Release(left, right)
