"""LTL → Büchi translation against the lasso semantics of tests/symbolic/test_symbolic_oracle.py, and sizes.

The ground truth is the formula's own semantics on lasso words (least / greatest fixpoints over the
lasso positions).  Sizes are checked against the ltl2ba 1.3 state counts listed in
docs/concepts/symbolic-controller.md#from-formula-to-automaton.
"""

from __future__ import annotations

import itertools
import random

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_symbolic_oracle import all_lassos, holds, lassos, powerset, random_formulas

from rip_opt.errors import LTLSyntaxError, RipOptError
from rip_opt.symbolic import BuchiAutomaton, Guard, parse_ltl, translate
from rip_opt.symbolic.alternating import build_vwaa
from rip_opt.symbolic.ast import Formula, simplify_nnf, to_nnf
from rip_opt.symbolic.buchi import degeneralise, simplify_buchi
from rip_opt.symbolic.generalized import build_tgba
from rip_opt.symbolic.guards import Cube, GuardFactory, Literal, simplify_mask_cubes


def _check_random(formula: Formula, atoms: tuple[str, ...], words: list) -> None:
    automaton = translate(formula)
    for prefix, cycle in words:
        assert automaton.accepts(prefix, cycle) == holds(formula, prefix, cycle), (
            str(formula), [sorted(x) for x in prefix], [sorted(x) for x in cycle]
        )


@pytest.mark.parametrize("n_atoms", [2, 3, 4])
@pytest.mark.parametrize(("negation", "next_op"), [(True, True), (False, False), (True, False), (False, True)])
def test_random_formulas_agree_with_semantics(n_atoms: int, negation: bool, next_op: bool) -> None:
    atoms = tuple("abcd"[:n_atoms])

    @settings(max_examples=25, deadline=None, derandomize=True)
    @given(
        random_formulas(atoms, max_depth=5, negation=negation, next_op=next_op),
        st.lists(lassos(atoms, max_prefix=3, max_cycle=3), min_size=20, max_size=20),
    )
    def check(formula: Formula, words: list) -> None:
        _check_random(formula, atoms, words)

    check()


# Formulas chosen to exercise every operator, nesting of U/R, negation and X.
EXHAUSTIVE = [
    "a", "!a", "X a", "X !a & X X b", "a U b", "a R b", "F a", "G a", "GF a", "FG a", "GF a & GF b",
    "FG a | GF b", "G(a -> F b)", "G(a -> X b)", "a U (b R a)", "(a U b) U a", "!(a U b)", "a U (!b & G b)",
    "F(a & F b)", "F(a & X(!a U b))", "G(a | X G b)", "GF a -> GF b", "(a <-> X b) U b", "X(a R X !b)",
    "true", "false", "a & !a", "G(a & F !a)", "F G !a & G F a", "(a R b) & (b U !a)",
]


@pytest.mark.parametrize("text", EXHAUSTIVE)
def test_every_short_lasso_over_two_atoms(text: str) -> None:
    formula = parse_ltl(text)
    automaton = translate(formula)
    for prefix, cycle in all_lassos(("a", "b"), max_length=4):
        assert automaton.accepts(prefix, cycle) == holds(formula, prefix, cycle), (text, prefix, cycle)


LTL2BA_STATES = {
    "F(a & F b)": 3,
    "F(a & F(b & F c))": 4,
    "GF a & GF b": 3,
    "G(a -> F b)": 2,
    "a U b": 2,
    "F(g1 & F r1) & F(g2 & F r2)": 12,
    "F(g1 & F r1) & F(g2 & F r2) & F(g3 & F r3)": 40,
    "F(g1 & F r1) & F(g2 & F r2) & F(g3 & F r3) & F(g4 & F r4)": 132,
    "GF(a & F(b & F c))": 9,
    "F a & F b & F c": 8,
}


@pytest.mark.parametrize(("text", "reference"), LTL2BA_STATES.items())
def test_no_larger_than_ltl2ba(text: str, reference: int) -> None:
    automaton = translate(text)
    assert automaton.n_states <= reference
    # and still right: spot-check lassos built from the atoms of the formula
    formula = parse_ltl(text)
    atoms = sorted(automaton.atoms)
    rng_words = itertools.islice(itertools.product(powerset(atoms[:3]), repeat=3), 0, 200, 7)
    for word in rng_words:
        prefix, cycle = list(word[:2]), list(word[2:])
        assert automaton.accepts(prefix, cycle) == holds(formula, prefix, cycle)


def test_automaton_structure_and_dot() -> None:
    automaton = translate("F(grasp(m1) & F release(m1, l1))")
    assert isinstance(automaton, BuchiAutomaton)
    assert isinstance(automaton.graph, nx.DiGraph)
    assert automaton.atoms == frozenset({"grasp(m1)", "release(m1, l1)"})
    assert automaton.initial in automaton.graph
    assert automaton.accepting <= set(automaton.graph.nodes)
    for _, _, data in automaton.graph.edges(data=True):
        guard = data["guard"]
        assert isinstance(guard, Guard) and not guard.is_false()
        cubes = list(guard.cubes)
        for x, y in itertools.permutations(cubes, 2):
            assert not x.implies(y), "guards must be antichains of minimal cubes"
    dot = automaton.to_dot()
    assert dot.startswith("digraph") and dot.count("->") == automaton.n_edges + 1
    assert automaton.accepts([frozenset({"grasp(m1)"}), frozenset({"release(m1, l1)"})], [frozenset()])
    assert not automaton.accepts([frozenset({"release(m1, l1)"}), frozenset({"grasp(m1)"})], [frozenset()])


def test_atoms_outside_the_formula_are_ignored() -> None:
    automaton = translate("G a")
    assert automaton.accepts([], [frozenset({"a", "zzz"})])
    assert not automaton.accepts([frozenset({"zzz"})], [frozenset({"a"})])


def test_bad_inputs() -> None:
    with pytest.raises(LTLSyntaxError):
        translate("F (a &")
    with pytest.raises(LTLSyntaxError, match="translate expects"):
        translate(42)  # type: ignore[arg-type]
    with pytest.raises(RipOptError, match="cycle"):
        translate("F a").accepts([frozenset({"a"})], [])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.lists(st.tuples(st.sampled_from("abc"), st.booleans()), max_size=3), max_size=4),
    st.lists(st.lists(st.tuples(st.sampled_from("abc"), st.booleans()), max_size=3), max_size=4),
)
def test_guard_operations_match_brute_force(left: list, right: list) -> None:
    def guard(spec: list) -> Guard:
        return Guard(frozenset(Cube(frozenset(Literal(x, p) for x, p in cube)) for cube in spec))

    def brute(spec: list, letter: frozenset[str]) -> bool:
        return any(
            all((x in letter) == p for x, p in cube) for cube in spec
        )

    g1, g2 = guard(left), guard(right)
    for letter in powerset("abc"):
        assert g1.satisfied_by(letter) == brute(left, letter)
        assert (g1 | g2).satisfied_by(letter) == (brute(left, letter) or brute(right, letter))
        assert (g1 & g2).satisfied_by(letter) == (brute(left, letter) and brute(right, letter))
        assert g1.simplified().satisfied_by(letter) == brute(left, letter)
    for guard_value in (g1 | g2, g1 & g2, g1.simplified()):
        for x, y in itertools.permutations(guard_value.cubes, 2):
            assert not x.implies(y)
        assert all(cube.is_consistent() for cube in guard_value.cubes)


def test_public_api_names() -> None:
    import rip_opt
    import rip_opt.symbolic.translation  # importing the module must not shadow the function

    assert rip_opt.translate is translate and callable(rip_opt.symbolic.translate)
    assert rip_opt.parse_ltl is parse_ltl
    assert rip_opt.BuchiAutomaton is BuchiAutomaton
    assert rip_opt.SymbolicController.__name__ == "SymbolicController"


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 7), st.integers(0, 7)), max_size=8))
def test_mask_cube_simplification_matches_brute_force(cubes: list[tuple[int, int]]) -> None:
    atoms = ("a", "b", "c")

    def holds_masks(spec: list[tuple[int, int]], letter: int) -> bool:
        return any((pos & ~letter) == 0 and (neg & letter) == 0 for pos, neg in spec)

    simple = simplify_mask_cubes(cubes)
    guard = GuardFactory(atoms).guard(cubes)
    for letter in range(8):
        expected = holds_masks(cubes, letter)
        assert holds_masks(simple, letter) == expected
        assert guard.satisfied_by(frozenset(atoms[i] for i in range(3) if letter >> i & 1)) == expected
    assert all(not (pos & neg) for pos, neg in simple)
    for (p1, n1), (p2, n2) in itertools.permutations(simple, 2):
        assert not ((p2 & ~p1) == 0 and (n2 & ~n1) == 0), "a cube implied by another was kept"


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    random_formulas(("a", "b"), max_depth=5),
    st.randoms(use_true_random=False),
    st.lists(lassos(("a", "b"), max_prefix=3, max_cycle=3), min_size=15, max_size=15),
)
def test_every_degeneralisation_order_gives_the_language(formula: Formula, rng: random.Random, words: list) -> None:
    vwaa = build_vwaa(simplify_nnf(to_nnf(formula)))
    tgba = build_tgba(vwaa)
    order = list(range(tgba.n_sets))
    rng.shuffle(order)
    trans, accepting = simplify_buchi(*degeneralise(tgba, order))
    automaton = BuchiAutomaton.from_masks(trans, accepting, vwaa.atoms)
    for prefix, cycle in words:
        assert automaton.accepts(prefix, cycle) == holds(formula, prefix, cycle), (str(formula), order)


def test_degeneralisation_order_must_be_a_permutation() -> None:
    tgba = build_tgba(build_vwaa(to_nnf(parse_ltl("GF a & GF b"))))
    with pytest.raises(ValueError, match="permutation"):
        degeneralise(tgba, [0, 0])
