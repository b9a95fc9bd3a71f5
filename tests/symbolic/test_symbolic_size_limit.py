"""The translator's size limits: formulas whose explicit automaton explodes are refused with
:class:`AutomatonTooLarge` after a bounded amount of work, and the controller falls back to the lazy
product when it chose the explicit one itself.  Plans are checked with the lasso semantics."""

from __future__ import annotations

import pytest
from test_symbolic_oracle import holds

import rip_opt.symbolic.alternating as alternating
import rip_opt.symbolic.generalized as generalized
from rip_opt.cli import main
from rip_opt.commands import EXIT_BAD_INPUT
from rip_opt.errors import AutomatonTooLarge
from rip_opt.sweep.studies.ltl import ltl_formula
from rip_opt.symbolic import SymbolicController, parse_ltl, translate
from rip_opt.symbolic.ast import simplify_nnf, to_nnf
from rip_opt.symbolic.controller import AutomatonMethod


def _conjunction(template: str, n: int) -> str:
    return " & ".join(template.format(i=i) for i in range(1, n + 1))


@pytest.mark.parametrize("text", [
    ltl_formula("pick-and-place", 9),  # 3⁹ states: minutes without the limit
    _conjunction("F a{i}", 40),  # one configuration whose product has 2⁴⁰ transitions
    _conjunction("GF a{i}", 40),  # the G conjuncts merge into one VWAA state with 2⁴⁰ transitions
])
def test_exploding_formulas_are_refused(text: str) -> None:
    with pytest.raises(AutomatonTooLarge, match="lazy"):
        translate(text)


def test_the_largest_benchmark_formula_still_translates() -> None:
    # pick-and-place-5 (243 states, 3⁵) stays far inside the limit; its language is checked elsewhere
    automaton = translate(ltl_formula("pick-and-place", 5))
    assert automaton.n_states == 3**5


def test_a_tight_vwaa_limit_refuses_and_a_loose_one_accepts() -> None:
    nnf = parse_ltl(_conjunction("GF a{i}", 3))
    merged = simplify_nnf(to_nnf(nnf))
    with pytest.raises(AutomatonTooLarge):
        alternating.build_vwaa(merged, max_transitions=1)
    assert alternating.build_vwaa(merged).states


def _plan_word(controller: SymbolicController) -> list[frozenset[str]]:
    plan = controller.plan()
    assert plan.cycle == ()  # these tasks end by idling
    return [action.letter for action in plan.prefix]


def test_auto_controller_falls_back_to_lazy(monkeypatch: pytest.MonkeyPatch) -> None:
    task = "F grasp(a) & F release(a, r) & F grasp(b)"
    monkeypatch.setattr(generalized, "MAX_PRODUCT_TRANSITIONS", 3)
    with pytest.raises(AutomatonTooLarge):
        SymbolicController(task, ["a", "b"], ["r"], method="explicit")
    controller = SymbolicController(task, ["a", "b"], ["r"])
    assert controller.method is AutomatonMethod.LAZY
    assert controller.automaton is None
    word = _plan_word(controller)
    assert holds(parse_ltl(task), word, [frozenset()])  # the plan satisfies the task by the semantics


def test_cli_ltl_refuses_with_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", ltl_formula("pick-and-place", 9)]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "product pairs" in err and "lazy" in err
