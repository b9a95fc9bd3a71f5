"""Every executed action is a letter of the task's word, and success is checked on it (issue 11).

The reference is the lasso semantics of ``tests/symbolic/test_symbolic_oracle.py`` (``holds``), applied to the
word the result carries (``w · ∅^ω`` for the co-safe tasks used here), independent of the symbolic
controller's own bookkeeping and of the automaton pipeline.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from long_tests import first_seed_always
from test_symbolic_oracle import holds

from rip_opt.sim import FailureKind, MissionStatus, run_mission
from rip_opt.sim.audit import trace_clearance, word_from_trace, word_satisfies
from rip_opt.sweep.random_tasks import SOUNDNESS_FAMILIES, random_task, soundness_mission
from rip_opt.symbolic.parser import parse_ltl

FAST = {"planner": {"time_budget": 1000.0}}
FAILED_STATUSES = {MissionStatus.INFEASIBLE, MissionStatus.TIMEOUT, MissionStatus.ABORTED}


def semantics_accept(task: str, letters: tuple[frozenset[str], ...]) -> bool:
    return holds(parse_ltl(task), list(letters), [frozenset()])


def front_with_m2_in_l1(tmp_path: Path) -> Path:
    """Issue 11 point 1: ``front`` with a second object lying in the target region ``l1``."""
    text = resources.files("rip_opt.world.scenarios").joinpath("front.toml").read_text()
    text = text.replace('ltl = "F(grasp(m1) & F release(m1, l1))"',
                        'ltl = "F(grasp(m1) & F release(m1, l1)) & G !grasp(m2)"')
    text += """
[[objects]]
name = "m2"
radius = 0.2
position = [1.2, 6.6]
prior_mean = [1.2, 6.6]
prior_cov = [[0.001, 0.0], [0.0, 0.001]]
"""
    path = tmp_path / "front_m2.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_fix_mode_never_breaks_a_negated_grasp(tmp_path: Path, seed: int) -> None:
    path = front_with_m2_in_l1(tmp_path)
    task = "F(grasp(m1) & F release(m1, l1)) & G !grasp(m2)"
    result = run_mission(str(path), seed=seed, **FAST)
    assert all("grasp(m2)" not in letter for letter in result.letters), result.summary()
    if result.success:
        assert semantics_accept(task, result.letters), result.summary()
    else:
        assert result.status == MissionStatus.INFEASIBLE, result.summary()
        assert "grasp(m2)" in result.reason and "forbids" in result.reason, result.reason
        assert FailureKind.FIX_FORBIDDEN in result.causes


@pytest.mark.slow
def test_fix_steps_are_letters_of_the_word_when_the_task_allows_them(tmp_path: Path) -> None:
    """Same world without the negation: Fix mode runs, its steps appear in the word in order, and the
    semantics accept the word."""
    path = front_with_m2_in_l1(tmp_path)
    path.write_text(path.read_text().replace(" & G !grasp(m2)", ""))
    result = run_mission(str(path), seed=0, **FAST)
    assert result.success, result.summary()
    fixes = [w for w in result.word if w.fix]
    assert frozenset({"grasp(m2)"}) in [w.letter for w in fixes], result.summary()
    assert [w.time for w in result.word] == sorted(w.time for w in result.word)
    assert semantics_accept("F(grasp(m1) & F release(m1, l1))", result.letters)
    # Fix put-downs are empty letters or releases in a region the object really ended in.
    assert result.letters[-1] == frozenset({"release(m1, l1)"})


def test_audit_semantics_agree_with_the_reference_on_random_words() -> None:
    """The library's independent evaluator (used by the benchmarks) against the test oracle."""
    rng = np.random.default_rng(5)
    atoms = ["grasp(m1)", "grasp(m2)", "release(m1, l1)", "release(m2, l1)", "release(m1, l2)"]
    for k in range(300):
        task, _ = random_task(("m1", "m2"), ("l1", "l2"), rng)
        word = tuple(frozenset({atoms[int(i)]}) if i < len(atoms) else frozenset()
                     for i in rng.integers(0, len(atoms) + 1, int(rng.integers(0, 7))))
        assert word_satisfies(task, word) == semantics_accept(task, word), (k, task, word)


DOCUMENTED = set(FailureKind)


def _check_sound(family: str, seed: int) -> None:
    mission = soundness_mission(family, seed)
    scenario = mission.scenario
    result = run_mission(scenario, seed=seed, **FAST)
    assert result.status != MissionStatus.ERROR, result.summary()
    if result.status != MissionStatus.COLLISION:  # a collision stops the run mid-period
        assert word_from_trace(scenario, result) == result.letters, result.summary()
    if result.success:
        assert semantics_accept(scenario.task, result.letters), (scenario.task, result.summary())
        assert trace_clearance(scenario, result) >= 0.0
    else:
        assert result.status in FAILED_STATUSES, (scenario.task, result.summary())
        assert result.reason
        assert set(result.causes) <= DOCUMENTED
        if result.status == MissionStatus.INFEASIBLE:
            assert result.causes or "cannot be done" in result.reason


@pytest.mark.parametrize(("family", "seed"), [("front", 3), pytest.param("replan_occluded", 4, marks=pytest.mark.slow),
                                              pytest.param("front", 7, marks=pytest.mark.slow)])
def test_random_missions_with_random_tasks_are_sound(family: str, seed: int) -> None:
    _check_sound(family, seed)


@pytest.mark.slow
# seeds 0-3 always, 4-5 with RIP_OPT_LONG_TESTS=1; more seeds: benchmarks/bench_soundness.py (40 per family)
@pytest.mark.parametrize("seed", first_seed_always(tuple(range(6)), always=4))
@pytest.mark.parametrize("family", SOUNDNESS_FAMILIES)
def test_random_missions_with_random_tasks_are_sound_many(family: str, seed: int) -> None:
    _check_sound(family, seed)
