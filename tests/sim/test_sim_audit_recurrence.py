"""The audit's reading of recurrence tasks (:func:`rip_opt.sim.audit.recurrence_satisfies`): hand cases,
properties on random lassos checked against the oracle's semantics, and a real recurrence mission."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_symbolic_oracle import holds, random_formulas

import rip_opt
from rip_opt.sim.audit import is_false_success, recurrence_satisfies, task_accepts, word_satisfies
from rip_opt.symbolic.ast import format_formula
from rip_opt.world import load_scenario

A, B, C = frozenset({"a"}), frozenset({"b"}), frozenset({"c"})
E: frozenset[str] = frozenset()


@pytest.mark.parametrize(("task", "word", "expected"), [
    ("GF a & GF b", [A, B, A], True),  # (a b)^ω, one pass and the start of the next
    ("GF a & GF b", [A, A], False),  # b never happens
    ("GF a & FG !b", [B, A, A], True),  # u = b, c = a
    ("GF a & G !c", [A, C], False),  # every split keeps c in u or in c
    ("GF a & GF b", [A, B, C], True),  # the cycle may be the whole word
    ("GF a & GF b", [A, B, C, E], True),  # c = (a b c ∅)
    ("GF a", [], False),  # nothing executed
])
def test_hand_cases(task: str, word: list[frozenset[str]], expected: bool) -> None:
    assert recurrence_satisfies(task, word) is expected


letters = st.sets(st.sampled_from(["a", "b"])).map(frozenset)


@settings(max_examples=150, deadline=None)
@given(formula=random_formulas(("a", "b"), max_depth=3),
       prefix=st.lists(letters, max_size=3), cycle=st.lists(letters, min_size=1, max_size=3),
       passes=st.integers(1, 3), partial=st.integers(0, 2))
def test_a_satisfying_lasso_is_found_in_its_unrolling(formula, prefix, cycle, passes, partial) -> None:
    # Executing u · c^passes · (first letters of c): the audit must find a split whenever u · c^ω ⊨ φ.
    word = prefix + cycle * passes + cycle[:partial % len(cycle)]
    if holds(formula, prefix, cycle):
        assert recurrence_satisfies(format_formula(formula), word)


@settings(max_examples=100, deadline=None)
@given(word=st.lists(letters, min_size=1, max_size=6))
def test_a_safety_violation_is_never_accepted(word: list[frozenset[str]]) -> None:
    # G !a: every split u · c^ω contains the executed letters, so it holds iff no letter has a.
    assert recurrence_satisfies("G !a", word) is all("a" not in x for x in word)
    assert task_accepts("G !a", word) is all("a" not in x for x in word)


@pytest.mark.slow
def test_a_recurrence_mission_is_accepted_by_the_audit() -> None:
    scenario = load_scenario("rearrangement")
    task = "GF release(m1, l2) & GF release(m1, l3)"
    scenario = rip_opt.apply_overrides(scenario, {"task": task})
    result = rip_opt.run_mission(scenario, seed=0, mission={"n_cycles": 2})
    assert result.success, result.summary()
    assert not word_satisfies(task, result.letters)  # idling after the last release does not satisfy GF
    assert recurrence_satisfies(task, result.letters)
    assert not is_false_success(scenario, result)


def test_the_audit_judges_the_task_that_ran() -> None:
    scenario = load_scenario("front")  # its own task: F(grasp(m1) & F release(m1, l1))
    task = "F grasp(m1)"
    result = rip_opt.run_mission(scenario, seed=0, task=task)
    assert result.success and result.task == task, result.summary()
    assert not word_satisfies(scenario.task, result.letters)  # the file's task was not the one asked for
    assert not is_false_success(scenario, result)
    assert rip_opt.run_mission(scenario, seed=0, robot={"radius": -1.0}).task == ""  # never started
