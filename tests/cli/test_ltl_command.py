"""``rip-opt ltl``: automaton size, edges with guards, the plan of a task, and the --dot file."""

from __future__ import annotations

from pathlib import Path

import pytest

from rip_opt.cli import main


def test_ltl_task_prints_automaton_and_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dot = tmp_path / "a.dot"
    assert main(["ltl", "F(grasp(m1) & F release(m1,l1))", "--dot", str(dot)]) == 0
    out = capsys.readouterr().out
    assert "Büchi automaton: 3 states" in out
    assert "-> 2: release(m1, l1)" in out
    assert "plan prefix: grasp(m1), release(m1, l1)" in out and "plan cycle:  idle" in out
    text = dot.read_text()
    assert text.startswith("digraph") and "doublecircle" in text


def test_ltl_recurrence_plan_has_a_cycle(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", "GF release(m1, l1) & GF release(m1, l2)"]) == 0
    out = capsys.readouterr().out
    cycle = next(line for line in out.splitlines() if line.startswith("plan cycle:"))
    assert "release(m1, l1)" in cycle and "release(m1, l2)" in cycle


def test_ltl_generic_formula_has_no_plan(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", "G(a -> F b)"]) == 0
    out = capsys.readouterr().out
    assert "2 states" in out and "no plan" in out


def test_ltl_infeasible_and_bad_syntax(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", "F(grasp(m1) & grasp(m2))"]) == 1
    assert "several actions at once" in capsys.readouterr().out
    assert main(["ltl", "F (a &"]) == 2  # bad input
    assert "column 7" in capsys.readouterr().err
