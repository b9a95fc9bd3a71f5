"""Parser, printer and negation normal form of the LTL syntax (DESIGN §4)."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from test_symbolic_oracle import all_lassos, holds, random_formulas

from rip_opt.errors import LTLSyntaxError
from rip_opt.symbolic.ast import (
    FALSE,
    TRUE,
    And,
    Atom,
    Finally,
    Formula,
    Globally,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Release,
    Until,
    subformulas,
    to_nnf,
)
from rip_opt.symbolic.parser import parse_ltl

a, b, c = Atom("a"), Atom("b"), Atom("c")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a & b | c", Or(And(a, b), c)),
        ("a | b & c", Or(a, And(b, c))),
        ("a && b || c", Or(And(a, b), c)),
        ("a -> b -> c", Implies(a, Implies(b, c))),
        ("a <-> b -> c", Iff(a, Implies(b, c))),
        ("a U b U c", Until(a, Until(b, c))),
        ("a U b & c", And(Until(a, b), c)),
        ("a V b", Release(a, b)),
        ("a R b", Release(a, b)),
        ("!a U b", Until(Not(a), b)),
        ("F G a", Finally(Globally(a))),
        ("GF a", Globally(Finally(a))),
        ("[]<> a", Globally(Finally(a))),
        ("<>[]a", Finally(Globally(a))),
        ("X X a", Next(Next(a))),
        ("!(a | b)", Not(Or(a, b))),
        ("true U false", Until(TRUE, FALSE)),
        ("(a)", a),
        ("p_1 & q2", And(Atom("p_1"), Atom("q2"))),
        ("F(grasp(m1) & F release( m1 ,l1 ))", Finally(And(Atom("grasp(m1)"), Finally(Atom("release(m1, l1)"))))),
        ("G !release(m1, l2)", Globally(Not(Atom("release(m1, l2)")))),
    ],
)
def test_precedence_and_atoms(text: str, expected: Formula) -> None:
    assert parse_ltl(text) == expected


@pytest.mark.parametrize(
    ("text", "column", "needle"),
    [
        ("a &", 4, "expected an atom"),
        ("(a | b", 7, "')'"),
        ("a b", 3, "binary operator"),
        ("", 1, "expected a formula"),
        ("a $ b", 3, "unexpected character"),
        ("pick(m1)", 1, "unknown action predicate 'pick'"),
        ("grasp(m1, l1)", 9, "')' after the 1 argument"),
        ("release(m1)", 11, "',' and the next argument"),
        ("release(m1, )", 13, "a region name"),
        ("F U a", 3, "expected an atom"),
        ("a U", 4, "expected an atom"),
        ("()", 2, "expected an atom"),
    ],
)
def test_errors_carry_column_and_expectation(text: str, column: int, needle: str) -> None:
    with pytest.raises(LTLSyntaxError) as info:
        parse_ltl(text)
    assert info.value.column == column
    assert needle in str(info.value)
    assert info.value.formula == text


def test_non_string_rejected() -> None:
    with pytest.raises(LTLSyntaxError, match="must be a string"):
        parse_ltl(3)  # type: ignore[arg-type]


@settings(max_examples=150, deadline=None)
@given(random_formulas(atoms=("a", "b", "grasp(m1)", "release(m1, l2)"), max_depth=5))
def test_print_parses_back_to_same_ast(formula: Formula) -> None:
    assert parse_ltl(str(formula)) == formula


NNF_ALLOWED = (type(TRUE), type(FALSE), Atom, And, Or, Next, Finally, Globally, Until, Release)


@settings(max_examples=150, deadline=None)
@given(random_formulas(atoms=("a", "b"), max_depth=4))
def test_nnf_shape_and_equivalence_on_all_short_lassos(formula: Formula) -> None:
    nnf = to_nnf(formula)
    for sub in subformulas(nnf):
        if isinstance(sub, Not):
            assert isinstance(sub.operand, Atom), f"negation above an atom in {nnf}"
        else:
            assert isinstance(sub, NNF_ALLOWED)
    for prefix, cycle in itertools.islice(all_lassos(("a", "b"), max_length=3), None):
        assert holds(formula, prefix, cycle) == holds(nnf, prefix, cycle), (str(formula), prefix, cycle)
