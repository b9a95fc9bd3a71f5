"""Parser, printer and negation normal form of the LTL syntax (docs/concepts/symbolic-controller.md#task-syntax)."""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import given, settings
from test_symbolic_oracle import all_lassos, holds, powerset, random_formulas

from rip_opt.errors import LTLSyntaxError
from rip_opt.symbolic import translate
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
    expanded_size,
    formula_height,
    formula_size,
    simplify_nnf,
    subformulas,
    to_nnf,
)
from rip_opt.symbolic.parser import MAX_FORMULA_DEPTH, MAX_FORMULA_SIZE, parse_ltl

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


# --- limits: formulas that would nest or grow without bound are refused before translation -----

def _timed(call: Callable[[Any], object], *args: Any) -> tuple[LTLSyntaxError | None, float]:
    start = time.perf_counter()
    try:
        call(*args)
    except LTLSyntaxError as error:
        return error, time.perf_counter() - start
    return None, time.perf_counter() - start


@pytest.mark.parametrize("call", [parse_ltl, translate], ids=["parse", "translate"])
def test_deep_next_chain_is_refused_with_the_column(call: Callable[[str], object]) -> None:
    error, elapsed = _timed(call, "X" * 900 + " p")
    assert error is not None and elapsed < 5.0
    assert f"deeper than {MAX_FORMULA_DEPTH}" in str(error) and "less nesting" in str(error)
    assert error.column == MAX_FORMULA_DEPTH + 1  # the first X past the limit


@pytest.mark.parametrize("call", [parse_ltl, translate], ids=["parse", "translate"])
def test_three_thousand_conjuncts_are_refused(call: Callable[[str], object]) -> None:
    text = " & ".join(f"a{i}" for i in range(3000))
    error, elapsed = _timed(call, text)
    assert error is not None and elapsed < 5.0
    assert f"more than {MAX_FORMULA_SIZE}" in str(error) and "5999 atoms and operators" in str(error)
    assert error.formula == text and text[error.column - 1 :].startswith("a1000")  # the 2001st node
    assert len(str(error)) < 600  # the message quotes an excerpt, not the whole formula


@pytest.mark.parametrize(
    "text",
    ["(" * 150 + "a" + ")" * 150, "a U " * 150 + "b", "a -> " * 150 + "b", "!" * 101 + "a", "x" * 100_001],
)
def test_other_deep_or_long_formulas_are_refused(text: str) -> None:
    error, elapsed = _timed(translate, text)
    assert error is not None and elapsed < 5.0


def test_formulas_at_the_limits_are_accepted() -> None:
    start = time.perf_counter()
    assert translate("X" * MAX_FORMULA_DEPTH + " p").n_states == MAX_FORMULA_DEPTH + 2
    assert translate("(" * (MAX_FORMULA_DEPTH - 1) + "a" + ")" * (MAX_FORMULA_DEPTH - 1)).n_states == 2
    chain = " & ".join(f"a{i}" for i in range(1000))  # 1999 nodes, stored as a balanced tree
    assert formula_height(parse_ltl(chain)) <= 10
    automaton = translate(chain)
    everything = frozenset(f"a{i}" for i in range(1000))
    assert automaton.accepts([everything], [frozenset()])
    assert not automaton.accepts([everything - {"a517"}], [frozenset()])
    assert time.perf_counter() - start < 20.0


def test_formula_objects_built_in_code_are_checked_too() -> None:
    deep: Formula = a
    for _ in range(900):  # built without recursion; translating it naively would recurse 900 deep
        deep = Next(deep)
    wide: Formula = a
    for i in range(3000):
        wide = And(wide, Atom(f"b{i}"))
    for node, needle in ((deep, "deeper than"), (wide, "more than")):
        error, elapsed = _timed(translate, node)
        assert error is not None and needle in str(error) and elapsed < 5.0


def test_chains_are_balanced_and_keep_their_meaning() -> None:
    d = Atom("d")
    assert parse_ltl("a & b & c") == And(And(a, b), c)
    assert parse_ltl("a & b & c & d") == And(And(a, b), And(c, d))
    assert parse_ltl("a | b | c | d & a") == Or(Or(a, b), Or(c, And(d, a)))
    assert parse_ltl("a -> b -> c") == Implies(a, Implies(b, c))


# --- NNF rewriting (simplify_nnf) ---------------------------------------------------------------

@settings(max_examples=300, deadline=None, derandomize=True)
@given(random_formulas(atoms=("a", "b"), max_depth=5))
def test_simplify_nnf_is_equivalent_on_all_short_lassos(formula: Formula) -> None:
    simple = simplify_nnf(to_nnf(formula))
    for sub in subformulas(simple):
        assert isinstance(sub, NNF_ALLOWED) or (isinstance(sub, Not) and isinstance(sub.operand, Atom))
    for prefix, cycle in all_lassos(("a", "b"), max_length=3):
        assert holds(formula, prefix, cycle) == holds(simple, prefix, cycle), (str(formula), str(simple))


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("(X a U X b) | !X(a U b)", "true"),  # valid (Somenzi–Bloem list)
        ("G(b | (X a & X !a))", "G b"),
        ("a & F !a & G a", "false"),
        ("G(a -> F b) & ((X a U X b) | !X(a U b))", "G (!a | F b)"),
        ("F G a & F G b", "F G (a & b)"),
        ("G F a | G F b", "G F (a | b)"),
        ("(a U b) | (a U c)", "a U (b | c)"),
    ],
)
def test_simplify_nnf_hand_cases(text: str, expected: str) -> None:
    assert simplify_nnf(to_nnf(parse_ltl(text))) == parse_ltl(expected)


def test_nested_equivalences_that_would_explode_are_refused() -> None:
    def nested(n: int) -> str:
        return "a0" + "".join(f" <-> (a{i}" for i in range(1, n)) + ")" * (n - 1)

    error, elapsed = _timed(translate, nested(30))  # about 5e9 operators once <-> is expanded
    assert error is not None and elapsed < 5.0 and "<->" in str(error)
    wide = parse_ltl(nested(8))
    assert expanded_size(wide) >= formula_size(to_nnf(wide))  # the bound is a bound
    automaton = translate(wide)  # the parity of 8 atoms: accepted, and right
    for letter in powerset([f"a{i}" for i in range(8)])[::7]:
        assert automaton.accepts([letter], [frozenset()]) == holds(wide, [letter], [frozenset()])
