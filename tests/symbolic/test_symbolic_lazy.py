"""The lazy automaton and search (rip_opt.symbolic.lazy) against independent references.

The controller tests of test_symbolic_controller.py run again here with every task on the lazy
path (the autouse fixture below); the lazy automaton is compared with the lasso semantics of
test_symbolic_oracle.py, and the lazy plans of large tasks are checked by that semantics.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_symbolic_controller import *  # noqa: F403  (the same tests, collected again on the lazy path)
from test_symbolic_controller import IDLE, gripper_allows
from test_symbolic_oracle import holds, lassos, random_formulas

import rip_opt.symbolic.controller as controller_module
from rip_opt.errors import LTLSyntaxError, TaskError, TaskInfeasible
from rip_opt.symbolic import SymbolicController, parse_ltl, translate
from rip_opt.symbolic.ast import And, Formula, atoms_of
from rip_opt.symbolic.controller import AutomatonMethod
from rip_opt.symbolic.lazy import LazyProduct, group_by_atoms, split_conjuncts


@pytest.fixture(autouse=True)
def _lazy_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(controller_module, "EXPLICIT_MAX_TEMPORAL", -1)


def test_the_fixture_puts_the_controller_on_the_lazy_path() -> None:
    assert SymbolicController("F grasp(m1)", ["m1"], ["l1"]).method is AutomatonMethod.LAZY
    explicit = SymbolicController("F grasp(m1)", ["m1"], ["l1"], method="explicit")
    assert explicit.method is AutomatonMethod.EXPLICIT


def conjunction(parts: list[Formula]) -> Formula:
    out = parts[0]
    for part in parts[1:]:
        out = And(out, part)
    return out


ATOMS = ["a", "b", "c", "d"]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    parts=st.lists(random_formulas(ATOMS, max_depth=2), min_size=1, max_size=4),
    words=st.lists(lassos(ATOMS), min_size=1, max_size=6),
)
def test_lazy_automaton_accepts_exactly_the_lassos_of_the_formula(parts, words) -> None:
    formula = conjunction(parts)
    product = LazyProduct(formula, (), set())
    explicit = translate(formula)
    for prefix, cycle in words:
        expected = holds(formula, prefix, cycle)
        assert product.accepts(prefix, cycle) is expected, (str(formula), prefix, cycle)
        assert explicit.accepts(prefix, cycle) is expected, (str(formula), prefix, cycle)


def test_conjuncts_are_grouped_by_shared_atoms() -> None:
    formula = parse_ltl("F a & G !b & (a U c) & F d & G(d -> F e)")
    groups = group_by_atoms(split_conjuncts(formula))
    atoms = sorted(sorted(set().union(*(atoms_of(f) for f in g))) for g in groups)
    assert atoms == [["a", "c"], ["b"], ["d", "e"]]


def pick_and_place(n: int) -> str:
    return " & ".join(f"F(grasp(m{i}) & F release(m{i}, l{i}))" for i in range(1, n + 1))


def rotate(n: int) -> str:
    return " & ".join(f"F(grasp(m{i}) & F release(m{i}, l{i % n + 1}))" for i in range(1, n + 1))


def mixed(n: int) -> str:
    """Pick-and-place with a safety part: object i never released in region i + 1 (n >= 2)."""
    safety = " & ".join(f"G !release(m{i}, l{i % n + 1})" for i in range(1, n + 1))
    return f"{pick_and_place(n)} & {safety}"


def run_to_idle(task: str, n: int) -> tuple[SymbolicController, list]:
    objects = [f"m{i}" for i in range(1, n + 1)]
    regions = [f"l{i}" for i in range(1, n + 1)]
    controller = SymbolicController(task, objects, regions)
    done = []
    while (action := controller.next_action()) is not None:
        done.append(action)
        controller.report_success(action)
        assert len(done) <= 4 * n
    return controller, done


@pytest.mark.parametrize("n", [3, 11, 14])
def test_coverage_is_planned_with_the_releases_the_gripper_needs(n: int) -> None:
    task = " & ".join(f"F grasp(m{i})" for i in range(1, n + 1))
    controller = SymbolicController(task, [f"m{i}" for i in range(1, n + 1)], ["l1"])
    plan = controller.plan()
    assert len(plan.prefix) == 2 * n - 1 and plan.idles  # n grasps, a release between each two
    assert gripper_allows(list(plan.prefix)) == plan.prefix[-1].obj
    assert holds(parse_ltl(task), [a.letter for a in plan.prefix], [IDLE])


@pytest.mark.parametrize(
    ("family", "n"),
    [(f, n) for f in (pick_and_place, rotate, mixed) for n in (1, 2, 5, 8, 12) if not (f is mixed and n == 1)],
)
def test_lazy_plans_of_large_tasks_satisfy_them_with_the_fewest_actions(family, n: int) -> None:
    task = family(n)
    controller, done = run_to_idle(task, n)
    assert controller.method is AutomatonMethod.LAZY
    word = [a.letter for a in done]
    assert holds(parse_ltl(task), word, [IDLE])
    assert gripper_allows(done) is None
    assert len(done) == 2 * n  # every object needs its grasp and its release, nothing more
    assert controller.is_satisfied(1) and controller.word_accepted(1)


def test_a_failed_grasp_is_retried_after_the_other_objects() -> None:
    n = 6
    objects = [f"m{i}" for i in range(1, n + 1)]
    regions = [f"l{i}" for i in range(1, n + 1)]
    task = pick_and_place(n)
    controller = SymbolicController(task, objects, regions)
    first = controller.next_action()
    assert first is not None and first.kind == "grasp"
    controller.report_failure(first)  # banned in this automaton state only
    done = []
    while (action := controller.next_action()) is not None:
        done.append(action)
        controller.report_success(action)
    assert done[0] != first and first in done
    assert len(done) == 2 * n and holds(parse_ltl(task), [a.letter for a in done], [IDLE])


def test_holding_an_object_whose_only_releases_are_forbidden_is_infeasible_with_reasons() -> None:
    controller = SymbolicController(
        "F(grasp(m1) & F release(m1, l1)) & F grasp(m2) & G !release(m1, l2) & G !release(m1, l3)",
        ["m1", "m2"], ["l1", "l2", "l3"],
    )
    controller.report_success(Action("grasp", "m1"))  # noqa: F405
    with pytest.raises(TaskInfeasible, match=r"release\(m1, l1\) failed"):
        controller.report_failure(Action("release", "m1", "l1"))  # noqa: F405


def test_huge_tasks_give_a_task_error_not_a_recursion_error() -> None:
    objects = [f"m{i}" for i in range(1, 1501)]
    regions = [f"l{i}" for i in range(1, 1501)]
    with pytest.raises((TaskError, LTLSyntaxError), match="more than"):  # the parser may refuse it first
        SymbolicController(pick_and_place(1500), objects, regions)
    with pytest.raises(TaskError, match="more than the 1000 supported"):  # under the parser's limit, over ours
        SymbolicController(pick_and_place(200), objects[:200], regions[:200])
    with pytest.raises((TaskError, LTLSyntaxError), match="nest"):
        SymbolicController("!" * 300 + "F grasp(m1)", ["m1"], ["l1"])
    with pytest.raises((TaskError, LTLSyntaxError), match="nest"):
        SymbolicController("(" * 2000 + "F grasp(m1)" + ")" * 2000, ["m1"], ["l1"])


def test_many_short_conjuncts_are_planned_lazily() -> None:
    # 150 conjuncts (899 nodes), all on one object: one component, planned at once
    task = " & ".join(["F(grasp(m1) & F release(m1, l1))"] * 150)
    controller = SymbolicController(task, ["m1"], ["l1"])
    assert controller.plan().prefix == (Action("grasp", "m1"), Action("release", "m1", "l1"))  # noqa: F405


def test_unknown_method_is_a_task_error() -> None:
    with pytest.raises(TaskError, match="method must be one of"):
        SymbolicController("F grasp(m1)", ["m1"], ["l1"], method="symbolic")
