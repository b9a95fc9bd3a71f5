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


# ---------------------------------------------------------------------------------------------
# Simplification of formulas in negation normal form (language-preserving rewriting).
#
# ``implies(a, b)`` is a sound syntactic test of ``a ⇒ b`` (every word satisfying ``a`` satisfies
# ``b``), by the rules of Somenzi & Bloem (CAV 2000) and Etessami & Holzmann (CONCUR 2000):
#
#     a ⇒ true,  false ⇒ b,  a ⇒ a,
#     a ⇒ b1 ∧ b2  if a ⇒ b1 and a ⇒ b2;      a ⇒ b1 ∨ b2  if a ⇒ b1 or a ⇒ b2;
#     a1 ∧ a2 ⇒ b  if a1 ⇒ b or a2 ⇒ b;       a1 ∨ a2 ⇒ b  if a1 ⇒ b and a2 ⇒ b;
#     a ⇒ b1 U b2  if a ⇒ b2;                 a1 U a2 ⇒ b  if a1 ⇒ b and a2 ⇒ b;
#     a1 R a2 ⇒ b  if a2 ⇒ b;                 a ⇒ b1 R b2  if a ⇒ b1 and a ⇒ b2;
#     a1 U a2 ⇒ b1 U b2 and a1 R a2 ⇒ b1 R b2  if a1 ⇒ b1 and a2 ⇒ b2;    X a ⇒ X b  if a ⇒ b,
#
# with ``F a = true U a`` and ``G a = false R a``.  :func:`simplify_nnf` rewrites bottom-up with
# equivalences that use it (``a`` ⇒ ``b`` gives ``a ∧ b = a``, ``a ∨ b = b``, ``a U b = b`` when
# ``a ⇒ b``, ``a R b = b`` when ``b ⇒ a``; ``a ⇒ ¬b`` gives ``a ∧ b = false``; ``¬a ⇒ b`` gives
# ``a ∨ b = true``) and the distributive laws
#
#     (a U c) ∧ (b U c) = (a ∧ b) U c      (a R b) ∧ (a R c) = a R (b ∧ c)
#     (a U b) ∨ (a U c) = a U (b ∨ c)      (a R c) ∨ (b R c) = (a ∨ b) R c
#     X a ∧ X b = X (a ∧ b)     X a ∨ X b = X (a ∨ b)     X a U X b = X (a U b)     X a R X b = X (a R b)
#     F G a ∧ F G b = F G (a ∧ b)          G F a ∨ G F b = G F (a ∨ b)
#
# each of which holds on every infinite word (the lasso-semantics tests check them).
# ---------------------------------------------------------------------------------------------

_IMPLIES_SIZE_LIMIT = 120
"""Implication tests are skipped (answer "unknown") on pairs larger than this many nodes in total."""


def formula_size(node: Formula) -> int:
    """Number of nodes of the syntax tree (computed without recursion)."""
    return sum(1 for _ in subformulas(node))


def formula_height(node: Formula) -> int:
    """Height of the syntax tree (an atom has height 0), computed without recursion."""
    height = 0
    stack: list[tuple[Formula, int]] = [(node, 0)]
    while stack:
        current, level = stack.pop()
        height = max(height, level)
        stack.extend((kid, level + 1) for kid in current.children())
    return height


def expanded_size(node: Formula) -> int:
    """An upper bound on the size of :func:`to_nnf` of ``node`` (without building it).

    ``e(atom) = 2`` (room for a negation), ``e(op x) = 1 + e(x)``, ``e(x op y) = 1 + e(x) + e(y)``
    and ``e(x <-> y) = 3 + 2 (e(x) + e(y))``, since ``x <-> y`` becomes ``(x & y) | (!x & !y)``;
    shared subformulas are counted once per occurrence, so nested ``<->`` grow exponentially.
    Computed without recursion, each distinct node object once.
    """
    known: dict[int, int] = {}
    stack: list[tuple[Formula, bool]] = [(node, False)]
    keep: list[Formula] = []  # keeps the counted nodes alive, so their ids are not reused
    while stack:
        current, expanded = stack.pop()
        if id(current) in known:
            continue
        kids = current.children()
        if not expanded and kids:
            stack.append((current, True))
            stack.extend((kid, False) for kid in kids if id(kid) not in known)
            continue
        total = sum(known[id(kid)] for kid in kids)
        if isinstance(current, Iff):
            value = 3 + 2 * total
        elif kids:
            value = 1 + total
        else:
            value = 2
        known[id(current)] = value
        keep.append(current)
    return known[id(node)]


def negate_nnf(node: Formula) -> Formula:
    """The negation normal form of ``!node``."""
    return _nnf(node, negate=True)


def _until_parts(node: Formula) -> tuple[Formula, Formula] | None:
    if isinstance(node, Until):
        return node.left, node.right
    if isinstance(node, Finally):
        return TRUE, node.operand
    return None


def _release_parts(node: Formula) -> tuple[Formula, Formula] | None:
    if isinstance(node, Release):
        return node.left, node.right
    if isinstance(node, Globally):
        return FALSE, node.operand
    return None


class _Simplifier:
    """Bottom-up rewriting of one NNF formula; memoises implication tests and results."""

    def __init__(self) -> None:
        self._implies: dict[tuple[int, int], tuple[Formula, Formula, bool]] = {}
        self._negated: dict[int, tuple[Formula, Formula]] = {}
        # keyed by id() (hashing a deep node costs its size); the node is kept so no id is reused
        self._done: dict[int, tuple[Formula, Formula]] = {}
        self._size: dict[int, tuple[Formula, int]] = {}

    def size(self, node: Formula) -> int:
        """Number of nodes of ``node`` (memoised)."""
        known = self._size.get(id(node))
        if known is not None:
            return known[1]
        value = 1
        for kid in node.children():
            value += self.size(kid)
        self._size[id(node)] = (node, value)
        return value

    def implies(self, a: Formula, b: Formula) -> bool:
        """Sound test of ``a ⇒ b`` (False means "not shown")."""
        if a == b or isinstance(b, TrueConst) or isinstance(a, FalseConst):
            return True
        if self.size(a) + self.size(b) > _IMPLIES_SIZE_LIMIT:
            return False
        key = (id(a), id(b))
        known = self._implies.get(key)
        if known is None:
            self._implies[key] = (a, b, False)  # guards against cycles through the rules
            value = self._implies_rules(a, b)
            self._implies[key] = (a, b, value)
            return value
        return known[2]

    def negate(self, node: Formula) -> Formula:
        """``negate_nnf(node)``, memoised (one object per input, so implication memos hit)."""
        known = self._negated.get(id(node))
        if known is None:
            known = (node, negate_nnf(node))
            self._negated[id(node)] = known
        return known[1]

    def _implies_rules(self, a: Formula, b: Formula) -> bool:
        if isinstance(b, And) and self.implies(a, b.left) and self.implies(a, b.right):
            return True
        if isinstance(b, Or) and (self.implies(a, b.left) or self.implies(a, b.right)):
            return True
        if isinstance(a, Or) and self.implies(a.left, b) and self.implies(a.right, b):
            return True
        if isinstance(a, And) and (self.implies(a.left, b) or self.implies(a.right, b)):
            return True
        b_until, a_until = _until_parts(b), _until_parts(a)
        b_release, a_release = _release_parts(b), _release_parts(a)
        if b_until is not None and self.implies(a, b_until[1]):
            return True
        if a_release is not None and self.implies(a_release[1], b):
            return True
        if a_until is not None and self.implies(a_until[0], b) and self.implies(a_until[1], b):
            return True
        if b_release is not None and self.implies(a, b_release[0]) and self.implies(a, b_release[1]):
            return True
        same_until = a_until is not None and b_until is not None
        if same_until and self._pairwise(a_until, b_until):
            return True
        same_release = a_release is not None and b_release is not None
        if same_release and self._pairwise(a_release, b_release):
            return True
        if isinstance(a, Next) and isinstance(b, Next):
            return self.implies(a.operand, b.operand)
        return False

    def _pairwise(self, a: tuple[Formula, Formula] | None, b: tuple[Formula, Formula] | None) -> bool:
        """``a1 ⇒ b1`` and ``a2 ⇒ b2`` (monotonicity of ``U`` and ``R`` in both arguments)."""
        assert a is not None and b is not None
        return self.implies(a[0], b[0]) and self.implies(a[1], b[1])

    def contradicts(self, a: Formula, b: Formula) -> bool:
        """Sound test that ``a ∧ b`` is unsatisfiable."""
        if self.size(a) + self.size(b) > _IMPLIES_SIZE_LIMIT:
            return False
        return self.implies(a, self.negate(b)) or self.implies(b, self.negate(a))

    def complements(self, a: Formula, b: Formula) -> bool:
        """Sound test that ``a ∨ b`` is valid."""
        if self.size(a) + self.size(b) > _IMPLIES_SIZE_LIMIT:
            return False
        return self.implies(self.negate(a), b) or self.implies(self.negate(b), a)

    def run(self, node: Formula) -> Formula:
        """The simplified form of ``node`` (children first, then the node's own rules)."""
        order: list[Formula] = []
        stack = [node]
        while stack:  # post-order without recursion
            current = stack.pop()
            if id(current) in self._done:
                continue
            order.append(current)
            stack.extend(current.children())
        for current in reversed(order):
            if id(current) not in self._done:
                kids = [self._done[id(kid)][1] for kid in current.children()]
                self._done[id(current)] = (current, self.rewrite(current, kids))
        return self._done[id(node)][1]

    def rewrite(self, node: Formula, kids: list[Formula]) -> Formula:
        if isinstance(node, (TrueConst, FalseConst, Atom, Not)):
            return node
        if isinstance(node, Next):
            return self.next(kids[0])
        if isinstance(node, Finally):
            return self.until(TRUE, kids[0])
        if isinstance(node, Globally):
            return self.release(FALSE, kids[0])
        if isinstance(node, And):
            return self.conj(kids[0], kids[1])
        if isinstance(node, Or):
            return self.disj(kids[0], kids[1])
        if isinstance(node, Until):
            return self.until(kids[0], kids[1])
        if isinstance(node, Release):
            return self.release(kids[0], kids[1])
        raise TypeError(f"formula is not in negation normal form: {node!r}")

    def next(self, operand: Formula) -> Formula:
        # X G F a = G F a and X F G a = F G a (suffix-closed properties)
        if isinstance(operand, Globally) and isinstance(operand.operand, Finally):
            return operand
        if isinstance(operand, Finally) and isinstance(operand.operand, Globally):
            return operand
        return make_next(operand)

    def until(self, left: Formula, right: Formula) -> Formula:
        if isinstance(right, (TrueConst, FalseConst)) or isinstance(left, FalseConst):
            return right
        if self.implies(left, right):
            return right
        inner = _until_parts(right)
        if inner is not None and self.implies(left, inner[0]):  # a U (b U c) = b U c when a ⇒ b
            return right
        outer = _until_parts(left)
        if outer is not None and outer[0] == right:  # (a U b) U a = b U a
            return self.until(outer[1], right)
        if isinstance(left, Next) and isinstance(right, Next):
            return self.next(self.until(left.operand, right.operand))
        if isinstance(left, TrueConst) and isinstance(right, Next):  # F X a = X F a
            return self.next(self.until(TRUE, right.operand))
        if not isinstance(left, TrueConst) and self.implies(self.negate(right), left):
            return self.until(TRUE, right)  # a U b = F b when ¬b ⇒ a
        return make_until(left, right)

    def release(self, left: Formula, right: Formula) -> Formula:
        if isinstance(right, (TrueConst, FalseConst)) or isinstance(left, TrueConst):
            return right
        if self.implies(right, left):
            return right
        inner = _release_parts(right)
        if inner is not None and self.implies(inner[0], left):  # a R (b R c) = b R c when b ⇒ a
            return right
        if isinstance(left, FalseConst) and inner is not None:  # G (b R c) = G c
            return self.release(FALSE, inner[1])
        if isinstance(left, Next) and isinstance(right, Next):
            return self.next(self.release(left.operand, right.operand))
        if isinstance(left, FalseConst) and isinstance(right, Next):  # G X a = X G a
            return self.next(self.release(FALSE, right.operand))
        if not isinstance(left, FalseConst) and self.implies(left, self.negate(right)):
            return self.release(FALSE, right)  # a R b = G b when a ⇒ ¬b
        return make_release(left, right)

    def conj(self, left: Formula, right: Formula) -> Formula:
        if isinstance(left, FalseConst) or isinstance(right, FalseConst):
            return FALSE
        if self.implies(left, right):
            return left
        if self.implies(right, left):
            return right
        if self.contradicts(left, right):
            return FALSE
        lu, ru = _until_parts(left), _until_parts(right)
        lr, rr = _release_parts(left), _release_parts(right)
        if lu is not None and ru is not None and lu[1] == ru[1]:
            return self.until(self.conj(lu[0], ru[0]), lu[1])
        if lr is not None and rr is not None and lr[0] == rr[0]:
            return self.release(lr[0], self.conj(lr[1], rr[1]))
        if isinstance(left, Next) and isinstance(right, Next):
            return self.next(self.conj(left.operand, right.operand))
        if _is_fg(left) and _is_fg(right):
            return self.until(TRUE, self.release(FALSE, self.conj(_fg_core(left), _fg_core(right))))
        return make_and(left, right)

    def disj(self, left: Formula, right: Formula) -> Formula:
        if isinstance(left, TrueConst) or isinstance(right, TrueConst):
            return TRUE
        if self.implies(left, right):
            return right
        if self.implies(right, left):
            return left
        if self.complements(left, right):
            return TRUE
        lu, ru = _until_parts(left), _until_parts(right)
        lr, rr = _release_parts(left), _release_parts(right)
        if lu is not None and ru is not None and lu[0] == ru[0]:
            return self.until(lu[0], self.disj(lu[1], ru[1]))
        if lr is not None and rr is not None and lr[1] == rr[1]:
            return self.release(self.disj(lr[0], rr[0]), lr[1])
        if isinstance(left, Next) and isinstance(right, Next):
            return self.next(self.disj(left.operand, right.operand))
        if _is_gf(left) and _is_gf(right):
            return self.release(FALSE, self.until(TRUE, self.disj(_gf_core(left), _gf_core(right))))
        return make_or(left, right)


def _is_fg(node: Formula) -> bool:
    return isinstance(node, Finally) and isinstance(node.operand, Globally)


def _fg_core(node: Formula) -> Formula:
    assert isinstance(node, Finally) and isinstance(node.operand, Globally)
    return node.operand.operand


def _is_gf(node: Formula) -> bool:
    return isinstance(node, Globally) and isinstance(node.operand, Finally)


def _gf_core(node: Formula) -> Formula:
    assert isinstance(node, Globally) and isinstance(node.operand, Finally)
    return node.operand.operand


def simplify_nnf(node: Formula) -> Formula:
    """An equivalent, usually smaller NNF formula (rules in the comment above this function).

    The input must be in negation normal form (:func:`to_nnf`); so is the output.
    """
    return _Simplifier().run(node)
