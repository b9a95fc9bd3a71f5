"""SymbolicController against independent references: lasso semantics of the executed word,
brute-force shortest plans, and a gripper simulator written here."""

from __future__ import annotations

import itertools

import pytest
from test_symbolic_oracle import holds

from rip_opt.errors import LTLSyntaxError, TaskError, TaskInfeasible
from rip_opt.symbolic import Action, SymbolicController, parse_ltl

OBJECTS = ("m1", "m2")
REGIONS = ("l1", "l2")
IDLE = frozenset()


def grasp(obj: str) -> Action:
    return Action("grasp", obj)


def release(obj: str, region: str) -> Action:
    return Action("release", obj, region)


def gripper_allows(actions: list[Action], holding: str | None = None) -> str | bool | None:
    """Simulate the gripper; returns the final held object, or False when an action is not allowed."""
    for action in actions:
        if action.kind == "grasp":
            if holding is not None:
                return False
            holding = action.obj
        else:
            if holding != action.obj:
                return False
            holding = None
    return holding


def word_of(prefix: tuple[Action, ...], cycle: tuple[Action, ...]) -> tuple[list, list]:
    return [a.letter for a in prefix], ([a.letter for a in cycle] if cycle else [IDLE])


def executes(task: str, objects=OBJECTS, regions=REGIONS, max_steps: int = 40, n_cycles: int = 1):
    """Run the mission loop with every action succeeding; returns (controller, executed actions)."""
    controller = SymbolicController(task, objects, regions)
    done: list[Action] = []
    for _ in range(max_steps):
        if controller.is_satisfied(n_cycles):
            break
        action = controller.next_action()
        assert action is not None
        done.append(action)
        controller.report_success(action)
    return controller, done


def all_actions(objects=OBJECTS, regions=REGIONS) -> list[Action]:
    return [grasp(o) for o in objects] + [release(o, r) for o in objects for r in regions]


def brute_force_cost(
    task: str, idle_only: bool, objects=OBJECTS, regions=REGIONS, max_total: int = 4
) -> int | None:
    """Least |prefix| + |cycle| over gripper-valid lassos satisfying the task (idling costs 0).

    With ``idle_only`` only plans that end by idling (cycle = the empty letter) are considered.
    Returns None when nothing of total length <= max_total works.
    """
    formula = parse_ltl(task)
    actions = all_actions(objects, regions)
    for total in range(0, max_total + 1):
        for word in itertools.product(actions, repeat=total):
            for split in ([total] if idle_only else range(total + 1)):
                prefix, cycle = list(word[:split]), list(word[split:])
                end = gripper_allows(prefix)
                if end is False:
                    continue
                if cycle and gripper_allows(cycle, end) != end:
                    continue
                letters, cyc = word_of(tuple(prefix), tuple(cycle))
                if holds(formula, letters, cyc):
                    return total
    return None


SEQUENCING = {
    "F(grasp(m1) & F release(m1, l1))": [grasp("m1"), release("m1", "l1")],
    "F(grasp(m1) & F(release(m1, l2) & F(grasp(m2) & F release(m2, l1))))": [
        grasp("m1"), release("m1", "l2"), grasp("m2"), release("m2", "l1"),
    ],
    "F release(m2, l2)": [grasp("m2"), release("m2", "l2")],
}


@pytest.mark.parametrize(("task", "expected"), SEQUENCING.items())
def test_sequencing_gives_the_obvious_plan_and_is_satisfied_when_done(task: str, expected: list) -> None:
    controller = SymbolicController(task, OBJECTS, REGIONS)
    plan = controller.plan()
    assert list(plan.prefix) == expected and plan.idles
    for action in expected:
        assert not controller.is_satisfied(1)
        assert controller.next_action() == action
        controller.report_success(action)
    assert controller.is_satisfied(1) and controller.is_satisfied(5)
    assert controller.next_action() is None


TASKS = [
    "F(grasp(m1) & F release(m1, l1)) & F(grasp(m2) & F release(m2, l2))",
    "GF release(m1, l1) & GF release(m1, l2)",
    "F release(m1, l1) & G !release(m1, l2)",
    "F grasp(m1) & F grasp(m2)",
    "G(grasp(m1) -> F release(m1, l2)) & F grasp(m1)",
    "!grasp(m2) U release(m1, l1)",
    "GF grasp(m2) & G !release(m2, l1)",
    "F G !grasp(m1) & F release(m1, l2)",
]


@pytest.mark.parametrize("task", TASKS)
def test_executed_word_satisfies_task_and_plan_is_shortest(task: str) -> None:
    controller = SymbolicController(task, OBJECTS, REGIONS)
    plan = controller.plan()
    assert gripper_allows(list(plan.prefix)) is not False
    end = gripper_allows(list(plan.prefix))
    if plan.cycle:
        assert gripper_allows(list(plan.cycle), end) == end
    assert holds(parse_ltl(task), *word_of(plan.prefix, plan.cycle))
    cost = len(plan.prefix) + len(plan.cycle)
    shortest = brute_force_cost(task, idle_only=False)
    assert shortest is None or shortest <= cost
    if plan.idles:  # the prefix is the shortest action sequence after which idling satisfies the task
        expected = brute_force_cost(task, idle_only=True)
        assert (expected is None and cost > 4) or cost == expected
    _, done = executes(task, n_cycles=2)
    assert gripper_allows(done) is not False


def test_pick_and_place_two_objects() -> None:
    task = "F(grasp(m1) & F release(m1, l1)) & F(grasp(m2) & F release(m2, l2))"
    controller, done = executes(task)
    assert len(done) == 4 and gripper_allows(done) is None
    assert holds(parse_ltl(task), [a.letter for a in done], [IDLE])
    assert controller.next_action() is None


def test_recurrence_cycles() -> None:
    task = "GF release(m1, l1) & GF release(m1, l2)"
    controller, done = executes(task, n_cycles=3, max_steps=60)
    assert controller.is_satisfied(3) and controller.completed_cycles >= 3
    plan = controller.plan()
    assert plan.cycle and not plan.idles
    assert holds(parse_ltl(task), [], [a.letter for a in plan.cycle])
    releases = [a.region for a in done if a.kind == "release"]
    assert releases.count("l1") >= 3 and releases.count("l2") >= 3
    assert controller.next_action() is not None  # a recurrence never ends


def test_two_simultaneous_actions_are_infeasible() -> None:
    with pytest.raises(TaskInfeasible, match="several actions at once"):
        SymbolicController("F(grasp(m1) & grasp(m2))", OBJECTS, REGIONS)
    with pytest.raises(TaskInfeasible, match="several actions at once"):
        SymbolicController("F(grasp(m1) & F(release(m1, l1) & release(m1, l2)))", OBJECTS, REGIONS)


def test_contradictory_safety_is_infeasible() -> None:
    with pytest.raises(TaskInfeasible, match="unsatisfiable"):
        SymbolicController("G !release(m1, l2) & F release(m1, l2)", OBJECTS, REGIONS)


def test_failure_switches_to_the_other_object_then_infeasible_with_both_reasons() -> None:
    controller = SymbolicController("F grasp(m1) | F grasp(m2)", OBJECTS, REGIONS)
    assert controller.next_action() == grasp("m1")
    controller.report_failure(grasp("m1"))
    assert controller.next_action() == grasp("m2")
    with pytest.raises(TaskInfeasible) as info:
        controller.report_failure(grasp("m2"))
    message = str(info.value)
    assert "grasp(m1) failed" in message and "grasp(m2) failed" in message and "holding nothing" in message


def test_failure_tries_another_action_into_the_same_state_first() -> None:
    task = "F(grasp(m1) & F(release(m1, l1) | release(m1, l2)))"
    controller = SymbolicController(task, OBJECTS, REGIONS)
    controller.report_success(controller.next_action())
    first = controller.next_action()
    assert first is not None and first.kind == "release"
    controller.report_failure(first)
    second = controller.next_action()
    assert second is not None and second.kind == "release" and second != first
    controller.report_success(second)
    assert controller.is_satisfied(1)


def test_negated_predicate_is_respected_and_explained() -> None:
    task = "F release(m1, l1) & G !release(m1, l2)"
    controller = SymbolicController(task, OBJECTS, REGIONS)
    assert release("m1", "l2") not in controller.plan().prefix
    controller.report_success(grasp("m1"))
    # holding m1, the only other move is release(m1, l2), which the task forbids: nothing is left
    with pytest.raises(TaskInfeasible, match=r"release\(m1, l1\) failed .* holding m1"):
        controller.report_failure(release("m1", "l1"))


def test_unplanned_success_is_tracked() -> None:
    controller = SymbolicController("F(grasp(m1) & F release(m1, l1))", OBJECTS, REGIONS)
    controller.report_success(grasp("m2"))
    controller.report_success(release("m2", "l2"))
    assert controller.next_action() == grasp("m1")
    with pytest.raises(TaskError, match="cannot have succeeded"):
        controller.report_success(release("m1", "l1"))


def test_violating_success_raises() -> None:
    controller = SymbolicController("G !grasp(m2) & F grasp(m1)", OBJECTS, REGIONS)
    with pytest.raises(TaskInfeasible, match="violated"):
        controller.report_success(grasp("m2"))


def test_already_satisfied_task_idles() -> None:
    controller = SymbolicController("G !release(m1, l2)", OBJECTS, REGIONS)
    assert controller.is_satisfied(1) and controller.next_action() is None


@pytest.mark.parametrize(
    ("task", "needle"),
    [
        ("X grasp(m1)", "next operator X"),
        ("F grasp(m9)", "unknown object 'm9'"),
        ("F release(m1, l7)", "unknown region 'l7'"),
        ("F a", "'a' is not an action predicate"),
    ],
)
def test_inadmissible_tasks(task: str, needle: str) -> None:
    with pytest.raises(TaskError, match=needle.replace("(", r"\(")):
        SymbolicController(task, OBJECTS, REGIONS)


def test_bad_arguments() -> None:
    with pytest.raises(LTLSyntaxError):
        SymbolicController("F grasp(m1", OBJECTS, REGIONS)
    with pytest.raises(TaskError, match="unique"):
        SymbolicController("F grasp(m1)", ["m1", "m1"], REGIONS)
    with pytest.raises(TaskError, match="sequence of name strings"):
        SymbolicController("F grasp(m1)", "m1", REGIONS)
    controller = SymbolicController("F grasp(m1)", OBJECTS, REGIONS)
    with pytest.raises(TaskError, match="not an action of this controller"):
        controller.report_success(grasp("m7"))
    with pytest.raises(TaskError, match="n_cycles"):
        controller.is_satisfied(-1)


def test_action_atoms_round_trip() -> None:
    for action in all_actions():
        assert Action.from_atom(action.atom) == action
    assert Action.from_atom("a") is None
    assert release("m1", "l1").atom == "release(m1, l1)"


# ----------------------------------------------------------------- the executed word (every step a letter)
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from test_symbolic_oracle import random_formulas  # noqa: E402

from rip_opt.symbolic import WordStep  # noqa: E402

ACTION_ATOMS = [a.atom for a in all_actions()]


def steps_from(holding: str | None, objects=OBJECTS, regions=REGIONS) -> list[WordStep]:
    """Every step the gripper allows: grasps or a pause when empty, releases or a put-down when holding."""
    if holding is None:
        return [WordStep(grasp(o).letter, o) for o in objects] + [WordStep(IDLE, None)]
    return [WordStep(release(holding, r).letter, None) for r in regions] + [WordStep(IDLE, None)]


def continuation_exists(formula, word: list, holding: str | None, max_total: int = 3) -> bool:
    """Brute force: some gripper-valid lasso of single actions (or idling) after ``word`` satisfies it."""
    actions = all_actions()
    for total in range(0, max_total + 1):
        for cont in itertools.product(actions, repeat=total):
            for split in range(total + 1):
                prefix, cycle = list(cont[:split]), list(cont[split:])
                end = gripper_allows(prefix, holding)
                if end is False or (cycle and gripper_allows(cycle, end) != end):
                    continue
                letters, cyc = word_of(tuple(prefix), tuple(cycle))
                if holds(formula, word + letters, cyc):
                    return True
    return False


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    formula=random_formulas(ACTION_ATOMS, max_depth=3, next_op=False),
    choices=st.lists(st.integers(min_value=0, max_value=2), max_size=6),
)
def test_admits_execute_and_word_acceptance_follow_the_lasso_semantics(formula, choices) -> None:
    try:
        controller = SymbolicController(str(formula), OBJECTS, REGIONS)
    except TaskInfeasible:
        assert not continuation_exists(formula, [], None)
        return
    word: list = []
    holding = None
    for choice in choices:
        options = steps_from(holding)
        step = options[choice % len(options)]
        admission = controller.admits([step])
        if not admission.ok:
            assert admission.reason
            assert not continuation_exists(formula, [*word, step.letter], step.holding_after)
            with pytest.raises(TaskInfeasible):
                controller.execute(step)
            word.append(step.letter)
            assert controller.executed_word == tuple(word)
            assert controller.word_accepted(1) is False
            return
        controller.execute(step)
        word.append(step.letter)
        holding = step.holding_after
        assert controller.executed_word == tuple(word) and controller.holding == holding
        # the plan from here is a gripper-valid continuation that satisfies the task
        plan = controller.plan()
        end = gripper_allows(list(plan.prefix), holding)
        assert end is not False and (not plan.cycle or gripper_allows(list(plan.cycle), end) == end)
        letters, cycle = word_of(plan.prefix, plan.cycle)
        assert holds(formula, word + letters, cycle)
    # no cycle was completed by these steps: only the idle reading w·∅^ω applies
    assert controller.word_accepted(1) is holds(formula, word, [IDLE])


def test_fix_step_forbidden_by_a_negated_predicate_is_named() -> None:
    task = "F(grasp(m1) & F release(m1, l1)) & G !grasp(m2)"
    controller = SymbolicController(task, OBJECTS, REGIONS)
    controller.report_success(grasp("m1"))
    put_down = WordStep(IDLE, None)
    assert controller.admits([put_down]).ok
    admission = controller.admits([put_down, WordStep(grasp("m2").letter, "m2")])
    assert not admission.ok and "grasp(m2) is forbidden by the task" in admission.reason
    assert controller.states and controller.holding == "m1"  # admits changes nothing
    controller.execute(put_down)
    assert controller.next_action() == grasp("m1")
    with pytest.raises(TaskInfeasible, match=r"grasp\(m2\) is forbidden"):
        controller.execute(WordStep(grasp("m2").letter, "m2"))


def test_step_after_which_the_task_is_lost_is_named() -> None:
    # holding m2, the gripper could only be emptied by a release the task forbids
    task = "F grasp(m1) & G !release(m2, l1) & G !release(m2, l2)"
    controller = SymbolicController(task, OBJECTS, REGIONS)
    admission = controller.admits([WordStep(grasp("m2").letter, "m2")])
    assert not admission.ok
    assert admission.reason == "after grasp(m2) the task can no longer be satisfied"
    # a put-down outside every region empties the gripper without a forbidden letter
    assert controller.admits([WordStep(grasp("m2").letter, "m2"), WordStep(IDLE, None)]).ok
    controller.execute(WordStep(IDLE, None))  # a pause with an empty gripper
    with pytest.raises(TaskInfeasible, match="can no longer be satisfied"):
        controller.execute(WordStep(grasp("m2").letter, "m2"))


def test_word_of_planned_and_fix_steps_is_accepted_when_done() -> None:
    task = "F(grasp(m1) & F release(m1, l1)) & F(grasp(m2) & F release(m2, l2))"
    controller = SymbolicController(task, OBJECTS, REGIONS)
    first = controller.next_action()
    assert first is not None
    controller.report_success(first)
    controller.execute(WordStep(IDLE, None))  # Fix: the held object put down outside every region
    while (action := controller.next_action()) is not None:
        assert not controller.word_accepted(1)
        controller.report_success(action)
    word = list(controller.executed_word)
    assert IDLE in word and controller.word_accepted(1) and holds(parse_ltl(task), word, [IDLE])


def test_recurrence_word_is_read_as_prefix_and_last_cycle() -> None:
    task = "GF release(m1, l1) & GF release(m1, l2)"
    controller, done = executes(task, n_cycles=2, max_steps=60)
    word = list(controller.executed_word)
    assert word == [a.letter for a in done]
    assert controller.word_accepted(2) and not controller.word_accepted(3)
    assert not holds(parse_ltl(task), word, [IDLE])  # idling after the cycles would not do
    cycle = [a.letter for a in controller.plan().cycle]
    assert holds(parse_ltl(task), word[: len(word) - len(cycle)], cycle)


def test_bad_steps_are_rejected() -> None:
    controller = SymbolicController("F grasp(m1)", OBJECTS, REGIONS)
    with pytest.raises(TaskError, match="cannot leave the gripper"):
        controller.admits([WordStep(grasp("m1").letter, None)])
    with pytest.raises(TaskError, match="not one action"):
        controller.admits([WordStep(frozenset({"grasp(m1)", "grasp(m2)"}), "m1")])
    with pytest.raises(TaskError, match="WordStep"):
        controller.admits([grasp("m1")])  # type: ignore[list-item]
