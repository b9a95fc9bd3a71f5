"""Differential test of the translation against Debian's ``lbt`` (GPVW translator, a second opinion).

``lbt`` reads a formula in prefix notation on stdin and writes a state-based generalised Büchi
automaton in the lbtt text format; this file parses that format and decides lasso acceptance with
networkx, independently of rip_opt.  ``lbt`` is wrong on some formulas with negation
(docs/concepts/symbolic-controller.md#from-formula-to-automaton),
so only negation-free formulas are compared.  Skipped with a reason when ``lbt`` is missing, except
in CI (``CI=true``), where a missing ``lbt`` is a failure.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_symbolic_oracle import holds, lassos, random_formulas

from rip_opt.symbolic import translate
from rip_opt.symbolic.ast import (
    And,
    Atom,
    FalseConst,
    Finally,
    Formula,
    Globally,
    Next,
    Or,
    Release,
    TrueConst,
    Until,
)

LBT = shutil.which("lbt") or ("/usr/bin/lbt" if os.path.exists("/usr/bin/lbt") else None)
IN_CI = os.environ.get("CI", "").lower() == "true"

if LBT is None and IN_CI:
    pytest.fail("lbt is required in CI (install the Debian package 'lbt')", pytrace=False)
pytestmark = pytest.mark.skipif(LBT is None, reason="Debian 'lbt' not installed: differential test not run")

ATOMS = ("a", "b", "c")


def to_lbt(node: Formula, names: dict[str, str]) -> str:
    """Prefix notation of lbt: t f pN ! & | X F G U V."""
    if isinstance(node, TrueConst):
        return "t"
    if isinstance(node, FalseConst):
        return "f"
    if isinstance(node, Atom):
        return names[node.name]
    unary = {Next: "X", Finally: "F", Globally: "G"}
    binary = {And: "&", Or: "|", Until: "U", Release: "V"}
    for kind, symbol in unary.items():
        if isinstance(node, kind):
            return f"{symbol} {to_lbt(node.operand, names)}"
    for kind, symbol in binary.items():
        if isinstance(node, kind):
            return f"{symbol} {to_lbt(node.left, names)} {to_lbt(node.right, names)}"
    raise ValueError(f"not negation-free: {node}")


@dataclass
class LbtAutomaton:
    """State-based generalised Büchi automaton read from lbt's output."""

    n_sets: int
    initial: list[int]
    sets: dict[int, set[int]]
    edges: dict[int, list[tuple[int, list[str]]]]


def parse_lbt(text: str) -> LbtAutomaton:
    tokens = text.split()
    pos = 0

    def take() -> str:
        nonlocal pos
        pos += 1
        return tokens[pos - 1]

    n_states, n_sets = int(take()), int(take())
    initial: list[int] = []
    sets: dict[int, set[int]] = {}
    edges: dict[int, list[tuple[int, list[str]]]] = {}

    def read_guard() -> list[str]:
        out = []
        need = 1
        while need:
            token = take()
            out.append(token)
            need -= 1
            if token in ("&", "|", "i", "e", "^"):
                need += 2
            elif token == "!":
                need += 1
        return out

    for _ in range(n_states):
        state = int(take())
        if take() == "1":
            initial.append(state)
        sets[state] = set()
        while (token := take()) != "-1":
            sets[state].add(int(token))
        edges[state] = []
        while (token := take()) != "-1":
            edges[state].append((int(token), read_guard()))
    return LbtAutomaton(n_sets, initial, sets, edges)


def eval_prefix(guard: list[str], letter: frozenset[str], atom_of: dict[str, str]) -> bool:
    pos = 0

    def ev() -> bool:
        nonlocal pos
        token = guard[pos]
        pos += 1
        if token == "t":
            return True
        if token == "f":
            return False
        if token == "!":
            return not ev()
        if token in ("&", "|", "i", "e", "^"):
            x, y = ev(), ev()
            return {"&": x and y, "|": x or y, "i": (not x) or y, "e": x == y, "^": x != y}[token]
        return atom_of[token] in letter

    return ev()


def lbt_accepts(aut: LbtAutomaton, atom_of: dict[str, str], prefix: list, cycle: list) -> bool:
    letters = [frozenset(x) for x in (*prefix, *cycle)]
    n = len(letters)
    graph = nx.DiGraph()
    start = [(q, 0) for q in aut.initial]
    stack = list(start)
    seen = set(start)
    graph.add_nodes_from(start)
    while stack:
        q, i = stack.pop()
        j = i + 1 if i + 1 < n else len(prefix)
        for target, guard in aut.edges[q]:
            if eval_prefix(guard, letters[i], atom_of):
                graph.add_edge((q, i), (target, j))
                if (target, j) not in seen:
                    seen.add((target, j))
                    stack.append((target, j))
    for component in nx.strongly_connected_components(graph):
        nodes = list(component)
        if len(nodes) == 1 and not graph.has_edge(nodes[0], nodes[0]):
            continue
        covered = set().union(*(aut.sets[q] for q, _ in nodes))
        if all(k in covered for k in range(aut.n_sets)):
            return True
    return False


def run_lbt(formula: Formula) -> tuple[LbtAutomaton, dict[str, str]]:
    names = {atom: f"p{i}" for i, atom in enumerate(ATOMS)}
    assert LBT is not None
    result = subprocess.run(
        [LBT], input=to_lbt(formula, names) + "\n", capture_output=True, text=True, timeout=30, check=True
    )
    return parse_lbt(result.stdout), {v: k for k, v in names.items()}


def test_lbt_reader_on_known_formula() -> None:
    """The reader itself: lbt's automaton of GF a accepts (a ∅)^ω and rejects a ∅^ω."""
    aut, atom_of = run_lbt(Globally(Finally(Atom("a"))))
    assert lbt_accepts(aut, atom_of, [], [frozenset({"a"}), frozenset()])
    assert not lbt_accepts(aut, atom_of, [frozenset({"a"})], [frozenset()])


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    random_formulas(ATOMS, max_depth=5, negation=False, next_op=True),
    st.lists(lassos(ATOMS, max_prefix=3, max_cycle=3), min_size=15, max_size=15),
)
def test_same_language_as_lbt_on_negation_free_formulas(formula: Formula, words: list) -> None:
    ours = translate(formula)
    aut, atom_of = run_lbt(formula)
    for prefix, cycle in words:
        expected = lbt_accepts(aut, atom_of, prefix, cycle)
        assert ours.accepts(prefix, cycle) == expected, (str(formula), prefix, cycle)
        assert expected == holds(formula, prefix, cycle)
