"""Size and language of the translation on the published specification-pattern sets, against ltl2ba 1.3.

The formulas are the three lists LTL translators are usually compared on: Dwyer, Avrunin & Corbett's
property-specification patterns (55 formulas, ``dac``), Etessami & Holzmann's list (12, ``eh``) and
Somenzi & Bloem's list (27, ``sb``), in the form Spot's ``genltl --dac-patterns --eh-patterns
--sb-patterns`` lists them, written in our syntax (docs/concepts/symbolic-controller.md#task-syntax).  Weak until has no
operator here:
``a W b`` is written ``(a U b) | G a``.

The reference column is the number of states of the Büchi automaton (labels of the never claim)
that ltl2ba 1.3 (Gastin & Oddoux), run as ``ltl2ba -f`` on the Spin-syntax text of the same
formula (``[]``, ``<>``, ``V``, ``&&``, ``||``), printed.  The translation must never be larger,
and its language must agree with the formula's own lasso semantics (tests/symbolic/test_symbolic_oracle.py).
"""

from __future__ import annotations

import itertools
import random

import pytest
from test_symbolic_oracle import holds, powerset

from rip_opt.symbolic import parse_ltl, translate

PATTERNS: list[tuple[str, int, int, str]] = [
    # (set, number in the set, ltl2ba 1.3 states, formula)
    ("dac", 1, 1, "G !p0"),
    ("dac", 2, 4, "F p2 -> (!p0 U p2)"),
    ("dac", 3, 2, "G (p1 -> G !p0)"),
    ("dac", 4, 4, "G (((p1 & !p2) & F p2) -> (!p0 U p2))"),
    ("dac", 5, 4, "G ((p1 & !p2) -> ((!p0 U p2) | G !p0))"),
    ("dac", 6, 2, "F p0"),
    ("dac", 7, 4, "(!p2 U (p0 & !p2)) | G !p2"),
    ("dac", 8, 5, "G !p1 | F (p1 & F p0)"),
    ("dac", 9, 4, "G ((p1 & !p2) -> ((!p2 U (p0 & !p2)) | G !p2))"),
    ("dac", 10, 2, "G ((p1 & !p2) -> (!p2 U (p0 & !p2)))"),
    ("dac", 11, 6, "(!p0 U ((p0 U ((!p0 U ((p0 U G !p0) | G p0)) | G !p0)) | G p0)) | G !p0"),
    ("dac", 12, 8,
        "F p2 -> ((!p0 & !p2) U (p2 | ((p0 & !p2) U (p2 | ((!p0 & !p2) U (p2 | ((p0 & !p2) U (p2 | "
        "(!p0 U p2)))))))))"),
    ("dac", 13, 9,
        "F p1 -> (!p1 U (p1 & ((!p0 U ((p0 U ((!p0 U ((p0 U G !p0) | G p0)) | G !p0)) | G p0)) | G "
        "!p0)))"),
    ("dac", 14, 16,
        "G ((p1 & F p2) -> ((!p0 & !p2) U (p2 | ((p0 & !p2) U (p2 | ((!p0 & !p2) U (p2 | ((p0 & !p2) "
        "U (p2 | (!p0 U p2))))))))))"),
    ("dac", 15, 13,
        "G (p1 -> ((!p0 & !p2) U (p2 | ((p0 & !p2) U (p2 | ((!p0 & !p2) U (p2 | ((p0 & !p2) U ((p2 | "
        "((!p0 U p2) | G !p0)) | G p0)))))))))"),
    ("dac", 16, 1, "G p0"),
    ("dac", 17, 4, "F p2 -> (p0 U p2)"),
    ("dac", 18, 2, "G (p1 -> G p0)"),
    ("dac", 19, 4, "G (((p1 & !p2) & F p2) -> (p0 U p2))"),
    ("dac", 20, 4, "G ((p1 & !p2) -> ((p0 U p2) | G p0))"),
    ("dac", 21, 4, "(!p0 U p3) | G !p0"),
    ("dac", 22, 4, "F p2 -> (!p0 U (p3 | p2))"),
    ("dac", 23, 6, "G !p1 | F (p1 & ((!p0 U p3) | G !p0))"),
    ("dac", 24, 4, "G (((p1 & !p2) & F p2) -> (!p0 U (p3 | p2)))"),
    ("dac", 25, 4, "G ((p1 & !p2) -> ((!p0 U (p3 | p2)) | G !p0))"),
    ("dac", 26, 2, "G (p0 -> F p3)"),
    ("dac", 27, 6, "F p2 -> ((p0 -> (!p2 U (p3 & !p2))) U p2)"),
    ("dac", 28, 3, "G (p1 -> G (p0 -> F p3))"),
    ("dac", 29, 8, "G (((p1 & !p2) & F p2) -> ((p0 -> (!p2 U (p3 & !p2))) U p2))"),
    ("dac", 30, 9, "G ((p1 & !p2) -> (((p0 -> (!p2 U (p3 & !p2))) U p2) | G (p0 -> (!p2 U (p3 & !p2)))))"),
    ("dac", 31, 5, "F p0 -> (!p0 U ((p3 & !p0) & X (!p0 U p4)))"),
    ("dac", 32, 5, "F p2 -> (!p0 U (p2 | ((p3 & !p0) & X (!p0 U p4))))"),
    ("dac", 33, 5, "G !p1 | (!p1 U ((p1 & F p0) -> (!p0 U ((p3 & !p0) & X (!p0 U p4)))))"),
    ("dac", 34, 10, "G ((p1 & F p2) -> (!p0 U (p2 | ((p3 & !p0) & X (!p0 U p4)))))"),
    ("dac", 35, 10, "G (p1 -> (F p0 -> (!p0 U (p2 | ((p3 & !p0) & X (!p0 U p4))))))"),
    ("dac", 36, 5, "F (p3 & X F p4) -> (!p3 U p0)"),
    ("dac", 37, 6, "F p2 -> (!((p3 & !p2) & X (!p2 U (p4 & !p2))) U (p2 | p0))"),
    ("dac", 38, 7, "G !p1 | (!p1 U (p1 & (F (p3 & X F p4) -> (!p3 U p0))))"),
    ("dac", 39, 8, "G ((p1 & F p2) -> (!((p3 & !p2) & X (!p2 U (p4 & !p2))) U (p2 | p0)))"),
    ("dac", 40, 12, "G (p1 -> ((!((p3 & !p2) & X (!p2 U (p4 & !p2))) U (p2 | p0)) | G !(p3 & X F p4)))"),
    ("dac", 41, 11, "G ((p3 & X F p4) -> X F (p4 & F p0))"),
    ("dac", 42, 20, "F p2 -> (((p3 & X (!p2 U p4)) -> X (!p2 U (p4 & F p0))) U p2)"),
    ("dac", 43, 12, "G (p1 -> G ((p3 & X F p4) -> X (!p4 U (p4 & F p0))))"),
    ("dac", 44, 35, "G ((p1 & F p2) -> (((p3 & X (!p2 U p4)) -> X (!p2 U (p4 & F p0))) U p2))"),
    ("dac", 45, 31,
        "G (p1 -> (((p3 & X (!p2 U p4)) -> X (!p2 U (p4 & F p0))) U (p2 | G ((p3 & X (!p2 U p4)) -> X "
        "(!p2 U (p4 & F p0))))))"),
    ("dac", 46, 5, "G (p0 -> F (p3 & X F p4))"),
    ("dac", 47, 10, "F p2 -> ((p0 -> (!p2 U ((p3 & !p2) & X (!p2 U p4)))) U p2)"),
    ("dac", 48, 4, "G (p1 -> G (p0 -> (p3 & X F p4)))"),
    ("dac", 49, 16, "G ((p1 & F p2) -> ((p0 -> (!p2 U ((p3 & !p2) & X (!p2 U p4)))) U p2))"),
    ("dac", 50, 24, "G (p1 -> ((p0 -> (!p2 U ((p3 & !p2) & X (!p2 U p4)))) U (p2 | G (p0 -> (p3 & X F p4)))))"),
    ("dac", 51, 5, "G (p0 -> F ((p3 & !p5) & X (!p5 U p4)))"),
    ("dac", 52, 10, "F p2 -> ((p0 -> (!p2 U (((p3 & !p2) & !p5) & X ((!p2 & !p5) U p4)))) U p2)"),
    ("dac", 53, 4, "G (p1 -> G (p0 -> ((p3 & !p5) & X (!p5 U p4))))"),
    ("dac", 54, 16, "G ((p1 & F p2) -> ((p0 -> (!p2 U (((p3 & !p2) & !p5) & X ((!p2 & !p5) U p4)))) U p2))"),
    ("dac", 55, 24,
        "G (p1 -> ((p0 -> (!p2 U (((p3 & !p2) & !p5) & X ((!p2 & !p5) U p4)))) U (p2 | G (p0 -> ((p3 "
        "& !p5) & X (!p5 U p4))))))"),
    ("eh", 1, 2, "p0 U (p1 & G p2)"),
    ("eh", 2, 3, "p0 U (p1 & X (p2 U p3))"),
    ("eh", 3, 7, "p0 U (p1 & X (p2 & F (p3 & X F (p4 & X F (p5 & X F p6)))))"),
    ("eh", 4, 2, "F (p0 & X G p1)"),
    ("eh", 5, 4, "F (p0 & X (p1 & X F p2))"),
    ("eh", 6, 3, "F (p0 & X (p1 U p2))"),
    ("eh", 7, 5, "F G p0 | G F p1"),
    ("eh", 8, 2, "G (p0 -> (p1 U p2))"),
    ("eh", 9, 8, "G (p0 & X F (p1 & X F (p2 & X F p3)))"),
    ("eh", 10, 6, "(((G F p0 & G F p1) & G F p2) & G F p3) & G F p4"),
    ("eh", 11, 8, "((p0 U (p1 U p2)) | (p1 U (p2 U p0))) | (p2 U (p0 U p1))"),
    ("eh", 12, 4, "G (p0 -> (p1 U (G p2 | G p3)))"),
    ("sb", 1, 2, "p0 U p1"),
    ("sb", 2, 3, "p0 U (p1 U p2)"),
    ("sb", 3, 3, "!(p0 U (p1 U p2))"),
    ("sb", 4, 5, "G F p0 -> G F p1"),
    ("sb", 5, 6, "F p0 U G p1"),
    ("sb", 6, 4, "G p0 U p1"),
    ("sb", 7, 7, "!(F F p0 <-> F p1)"),
    ("sb", 8, 3, "!(G F p0 -> G F p1)"),
    ("sb", 9, 11, "!(G F p0 <-> G F p1)"),
    ("sb", 10, 2, "p0 R (p0 | p1)"),
    ("sb", 11, 1, "(X p0 U X p1) | !X (p0 U p1)"),
    ("sb", 12, 4, "(X p0 U p1) | !X (p0 U (p0 & p1))"),
    ("sb", 13, 6, "G (p0 -> F p1) & ((X p0 U p1) | !X (p0 U (p0 & p1)))"),
    ("sb", 14, 2, "G (p0 -> F p1) & ((X p0 U X p1) | !X (p0 U p1))"),
    ("sb", 15, 2, "G (p0 -> F p1)"),
    ("sb", 16, 3, "!G (p0 -> X (p1 R p2))"),
    ("sb", 17, 3, "!(F G p0 | F G p1)"),
    ("sb", 18, 3, "G (F p0 & F p1)"),
    ("sb", 19, 4, "F p0 & F !p0"),
    ("sb", 20, 21, "(X p1 & p2) R X (((p3 U p0) R p2) U (p3 R p2))"),
    ("sb", 21, 11, "((G (p1 | G F p0) & G (p2 | G F !p0)) | G p1) | G p2"),
    ("sb", 22, 12, "((G (p1 | F G p0) & G (p2 | F G !p0)) | G p1) | G p2"),
    ("sb", 23, 12, "!(((G (p1 | G F p0) & G (p2 | G F !p0)) | G p1) | G p2)"),
    ("sb", 24, 10, "!(((G (p1 | F G p0) & G (p2 | F G !p0)) | G p1) | G p2)"),
    ("sb", 25, 3, "G (p1 | X G p0) & G (p2 | X G !p0)"),
    ("sb", 26, 1, "G (p1 | (X p0 & X !p0))"),
    ("sb", 27, 2, "(p0 U p0) | (p1 U p0)"),
]

SET_SIZES = {"dac": 55, "eh": 12, "sb": 27}
LTL2BA_TOTALS = {"dac": 449, "eh": 54, "sb": 146}


def _ids() -> list[str]:
    return [f"{name}-{number}" for name, number, _, _ in PATTERNS]


def test_lists_are_complete() -> None:
    for name, size in SET_SIZES.items():
        numbers = [number for set_name, number, _, _ in PATTERNS if set_name == name]
        assert numbers == list(range(1, size + 1))
        assert sum(states for set_name, _, states, _ in PATTERNS if set_name == name) == LTL2BA_TOTALS[name]


@pytest.mark.parametrize(("name", "number", "reference", "text"), PATTERNS, ids=_ids())
def test_no_larger_than_ltl2ba(name: str, number: int, reference: int, text: str) -> None:
    automaton = translate(text)
    assert automaton.n_states <= reference, f"{name}={number}: {automaton.n_states} states, ltl2ba {reference}"


def _words(atoms: list[str], seed: int) -> list[tuple[list[frozenset[str]], list[frozenset[str]]]]:
    """Every lasso of length ≤ 2 over at most 3 of the atoms, then 150 seeded random lassos."""
    letters = powerset(atoms[:3])
    words = []
    for total in (1, 2):
        for word in itertools.product(letters, repeat=total):
            for split in range(total):
                words.append((list(word[:split]), list(word[split:])))
    rng = random.Random(seed)
    for _ in range(150):
        def letter() -> frozenset[str]:
            return frozenset(atom for atom in atoms if rng.random() < 0.5)

        prefix = [letter() for _ in range(rng.randint(0, 3))]
        cycle = [letter() for _ in range(rng.randint(1, 3))]
        words.append((prefix, cycle))
    return words


@pytest.mark.parametrize(("name", "number", "reference", "text"), PATTERNS, ids=_ids())
def test_same_language_as_semantics(name: str, number: int, reference: int, text: str) -> None:
    formula = parse_ltl(text)
    automaton = translate(formula)
    atoms = sorted(automaton.atoms)
    for prefix, cycle in _words(atoms, seed=1000 * len(name) + number):
        expected = holds(formula, prefix, cycle)
        assert automaton.accepts(prefix, cycle) == expected, (name, number, prefix, cycle)
