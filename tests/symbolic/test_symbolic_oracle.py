"""Reference semantics of LTL on lasso words, written independently of the translator.

A lasso ``prefix · cycle^ω`` has positions ``0..L-1`` (``L = |prefix| + |cycle|``); the successor of
the last position is ``|prefix|``.  Every subformula is evaluated to a truth vector over positions;
``U`` is the least and ``R`` the greatest fixpoint of its unfolding

    ψ1 U ψ2 = μx. ψ2 ∨ (ψ1 ∧ X x),        ψ1 R ψ2 = νx. ψ2 ∧ (ψ1 ∨ X x),

reached after at most ``L`` iterations.  This module also holds the formula and lasso generators
shared by the symbolic tests, and checks the evaluator itself on hand-made cases.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence

import pytest
from hypothesis import strategies as st

from rip_opt.symbolic.ast import (
    FALSE,
    TRUE,
    And,
    Atom,
    FalseConst,
    Finally,
    Formula,
    Globally,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Release,
    TrueConst,
    Until,
)

Letter = frozenset[str]


def truth_vector(node: Formula, letters: Sequence[Letter], loop_start: int) -> list[bool]:
    """Truth value of ``node`` at every position of the lasso (letters, successor of last = loop_start)."""
    n = len(letters)
    nxt = [i + 1 if i + 1 < n else loop_start for i in range(n)]

    def ev(f: Formula) -> list[bool]:
        if isinstance(f, TrueConst):
            return [True] * n
        if isinstance(f, FalseConst):
            return [False] * n
        if isinstance(f, Atom):
            return [f.name in letter for letter in letters]
        if isinstance(f, Not):
            return [not v for v in ev(f.operand)]
        if isinstance(f, (And, Or, Implies, Iff)):
            left, right = ev(f.left), ev(f.right)
            op = {
                And: lambda x, y: x and y,
                Or: lambda x, y: x or y,
                Implies: lambda x, y: (not x) or y,
                Iff: lambda x, y: x == y,
            }[type(f)]
            return [op(x, y) for x, y in zip(left, right, strict=True)]
        if isinstance(f, Next):
            inner = ev(f.operand)
            return [inner[nxt[i]] for i in range(n)]
        if isinstance(f, (Until, Finally)):
            left = [True] * n if isinstance(f, Finally) else ev(f.left)
            right = ev(f.operand if isinstance(f, Finally) else f.right)
            x = [False] * n
            for _ in range(n + 1):
                x = [right[i] or (left[i] and x[nxt[i]]) for i in range(n)]
            return x
        if isinstance(f, (Release, Globally)):
            left = [False] * n if isinstance(f, Globally) else ev(f.left)
            right = ev(f.operand if isinstance(f, Globally) else f.right)
            x = [True] * n
            for _ in range(n + 1):
                x = [right[i] and (left[i] or x[nxt[i]]) for i in range(n)]
            return x
        raise TypeError(f"unknown node {f!r}")

    return ev(node)


def holds(node: Formula, prefix: Sequence[Letter], cycle: Sequence[Letter]) -> bool:
    """Whether ``prefix · cycle^ω`` satisfies ``node``."""
    letters = [frozenset(x) for x in (*prefix, *cycle)]
    return truth_vector(node, letters, len(prefix))[0]


def powerset(atoms: Sequence[str]) -> list[Letter]:
    """Every letter over ``atoms``."""
    return [frozenset(c) for r in range(len(atoms) + 1) for c in itertools.combinations(atoms, r)]


def all_lassos(atoms: Sequence[str], max_length: int) -> Iterator[tuple[list[Letter], list[Letter]]]:
    """Every (prefix, cycle) with ``1 ≤ |cycle|`` and ``|prefix| + |cycle| ≤ max_length``."""
    letters = powerset(atoms)
    for total in range(1, max_length + 1):
        for word in itertools.product(letters, repeat=total):
            for split in range(total):
                yield list(word[:split]), list(word[split:])


def lassos(atoms: Sequence[str], max_prefix: int = 3, max_cycle: int = 3) -> st.SearchStrategy:
    """Random lasso words over ``atoms``."""
    letter = st.sets(st.sampled_from(list(atoms))).map(frozenset)
    return st.tuples(
        st.lists(letter, max_size=max_prefix), st.lists(letter, min_size=1, max_size=max_cycle)
    )


def random_formulas(
    atoms: Sequence[str], max_depth: int, negation: bool = True, next_op: bool = True
) -> st.SearchStrategy[Formula]:
    """Random formulas of depth ≤ ``max_depth`` over ``atoms`` (optionally without ``!``/``->``/``<->``, ``X``)."""
    leaves = st.sampled_from([Atom(x) for x in atoms] + [TRUE, FALSE])
    levels: list[st.SearchStrategy[Formula]] = [leaves]
    unary = [Finally, Globally] + ([Next] if next_op else []) + ([Not] if negation else [])
    binary = [And, Or, Until, Release] + ([Implies, Iff] if negation else [])
    for _ in range(max_depth):
        below = levels[-1]
        options: list[st.SearchStrategy[Formula]] = [leaves]
        options += [st.builds(op, below) for op in unary]
        options += [st.builds(op, below, below) for op in binary]
        # atoms weigh more at every level so formulas stay readable and varied
        levels.append(st.one_of(leaves, leaves, *options))
    return levels[-1]


A, B = Atom("a"), Atom("b")
ON: frozenset[str] = frozenset({"a"})
OFF: frozenset[str] = frozenset()


@pytest.mark.parametrize(
    ("formula", "prefix", "cycle", "expected"),
    [
        (Finally(A), [OFF, OFF], [ON, OFF], True),
        (Finally(A), [ON], [OFF], True),
        (Finally(A), [], [OFF], False),
        (Globally(A), [ON], [ON], True),
        (Globally(A), [ON, ON], [ON, OFF], False),
        (Globally(Finally(A)), [OFF], [OFF, ON], True),
        (Finally(Globally(A)), [], [OFF, ON], False),
        (Until(A, B), [ON, ON], [frozenset({"b"})], True),
        (Until(A, B), [], [ON], False),
        (Release(A, B), [], [frozenset({"b"})], True),
        (Release(A, B), [frozenset({"b"})], [OFF], False),
        (Release(A, B), [frozenset({"b"}), frozenset({"a", "b"})], [OFF], True),
        (Next(A), [OFF, ON], [OFF], True),
        (Next(Next(A)), [OFF], [OFF, ON], True),
        (Next(Next(A)), [OFF], [ON, OFF], False),
        (Next(Next(A)), [OFF], [ON, OFF, ON], False),
        (Next(Next(Next(A))), [OFF], [ON, OFF], True),
    ],
)
def test_reference_semantics_hand_cases(formula: Formula, prefix: list, cycle: list, expected: bool) -> None:
    assert holds(formula, prefix, cycle) is expected
