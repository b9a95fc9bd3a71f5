"""The team layer (rip_opt.symbolic.team): qualified atoms, the concurrency rule, allocation, failures.

The concurrency rule is checked against the independent lasso semantics of ``test_symbolic_oracle``: for an
admitted set of actions, every prefix of every completion order, followed by the planner's witness
continuation and ``∅^ω``, must satisfy the task.
"""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_symbolic_oracle import holds

from rip_opt.errors import TaskError, TaskInfeasible
from rip_opt.symbolic.actions import Action
from rip_opt.symbolic.team import TeamAction, TeamController, parse_team_task, split_atom, team_letter

OBJECTS = ("m1", "m2")
REGIONS = ("A", "B")
ROBOTS = ("r1", "r2")


def test_qualified_atoms_parse_to_canonical_strings() -> None:
    formula = parse_team_task("F grasp( m1 )@r1 & G !release(m2,B) @ r2 & F release(m1, A)", ROBOTS)
    from rip_opt.symbolic.ast import atoms_of

    assert atoms_of(formula) == {"grasp(m1)@r1", "release(m2, B)@r2", "release(m1, A)"}
    assert split_atom("release(m2, B)@r2") == (Action("release", "m2", "B"), "r2")
    assert split_atom("grasp(m1)") == (Action("grasp", "m1"), None)
    assert team_letter(Action("grasp", "m1"), "r1") == {"grasp(m1)", "grasp(m1)@r1"}


@pytest.mark.parametrize("task, words", [
    ("F grasp(m1)@r9", ["unknown robot 'r9'", "robots: r1, r2"]),
    ("F grasp(m1)@", ["needs a robot name"]),
    ("F grasp(m3)@r1", ["unknown object 'm3'"]),
    ("F release(m1, C)@r1", ["unknown region 'C'"]),
    ("F a@r1", ["'@' must follow an action atom"]),
])
def test_bad_team_atoms_are_refused_clearly(task: str, words: list[str]) -> None:
    with pytest.raises(TaskError) as info:
        TeamController(task, OBJECTS, REGIONS, ROBOTS)
    for word in words:
        assert word in str(info.value)


def test_a_qualified_atom_constrains_who() -> None:
    team = TeamController("F grasp(m1)@r2", OBJECTS, REGIONS, ROBOTS)
    picked = team.allocate(ROBOTS, lambda robot, action: 1.0 if robot == "r1" else 9.0)
    assert picked == [TeamAction("r2", Action("grasp", "m1"))]  # r1 is cheaper but its grasp does not count
    team.complete("r2", Action("grasp", "m1"))
    assert team.satisfied()
    assert holds(team.formula, team.word, [frozenset()])


def test_two_releases_are_serialised_when_one_completion_order_rejects() -> None:
    """``release(m1, A)`` must come first: run at once, the order "m2 first" violates ``!release(m2, B) U …``."""
    task = "(!release(m2, B) U release(m1, A)) & F release(m2, B)"
    team = TeamController(task, OBJECTS, REGIONS, ROBOTS)
    team.complete("r1", Action("grasp", "m1"))
    team.complete("r2", Action("grasp", "m2"))
    first, second = TeamAction("r1", Action("release", "m1", "A")), TeamAction("r2", Action("release", "m2", "B"))
    admission = team.admits([first, second])
    assert not admission.ok and "release(m2, B)@r2" in admission.reason
    # the independent semantics agrees: one completion order is fine, the other is rejected for good
    good = [*team.word, first.letter, second.letter]
    bad = [*team.word, second.letter, first.letter]
    assert holds(team.formula, good, [frozenset()])
    assert not any(holds(team.formula, [*bad, *rest], [frozenset()])
                   for rest in ([], [first.letter], [first.letter, second.letter]))
    assert team.read(team.read(team.states, second.letter), first.letter) == frozenset()
    # the planner serialises them: r1 releases, r2 waits, then r2 releases
    assert team.allocate(ROBOTS, lambda robot, action: 1.0) == [first]
    assert team.allocate(["r2"], lambda robot, action: 1.0) == []
    team.complete("r1", first.action)
    assert team.allocate(["r1", "r2"], lambda robot, action: 1.0) == [second]
    team.complete("r2", second.action)
    assert team.satisfied() and holds(team.formula, team.word, [frozenset()])


def test_independent_deliveries_run_at_once_and_the_cheaper_robot_wins() -> None:
    team = TeamController("F release(m1, A) & F release(m2, B)", OBJECTS, REGIONS, ROBOTS)
    cost = {("r1", "m1"): 1.0, ("r1", "m2"): 4.0, ("r2", "m1"): 3.0, ("r2", "m2"): 1.0}
    picked = team.allocate(ROBOTS, lambda robot, action: cost[robot, action.obj])
    assert sorted(picked) == [TeamAction("r1", Action("grasp", "m1")), TeamAction("r2", Action("grasp", "m2"))]


def test_a_failed_action_goes_to_another_robot_then_the_team_is_stuck() -> None:
    team = TeamController("F grasp(m1)", ("m1",), REGIONS, ROBOTS)  # one object: no detour left
    (first,) = team.allocate(ROBOTS, lambda robot, action: 1.0 if robot == "r1" else 2.0)
    assert first.robot == "r1"
    team.fail("r1", first.action, "unreachable")
    (second,) = team.allocate(ROBOTS, lambda robot, action: 1.0)
    assert second == TeamAction("r2", Action("grasp", "m1"))
    team.fail("r2", second.action, "unreachable")
    assert team.allocate(ROBOTS, lambda robot, action: 1.0) == []
    assert "grasp(m1)@r1 failed: unreachable" in team.stuck_reason()


def test_an_unsatisfiable_team_task_is_infeasible() -> None:
    with pytest.raises(TaskInfeasible):
        TeamController("F grasp(m1)@r1 & G !grasp(m1)", OBJECTS, REGIONS, ROBOTS)


# ---------------------------------------------------------------------- the property
ATOMS = [a.atom for a in (Action("grasp", "m1"), Action("grasp", "m2"), Action("release", "m1", "A"),
                          Action("release", "m2", "B"), Action("release", "m1", "B"), Action("release", "m2", "A"))]
QUALIFIED = [f"{a}@{r}" for a in ATOMS[:4] for r in ROBOTS]


@st.composite
def team_tasks(draw: st.DrawFn) -> str:
    """Reach, ordering and avoidance tasks over plain and qualified atoms (satisfiable by finite words)."""
    atom = st.sampled_from(ATOMS + QUALIFIED)
    parts = []
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["F", "FF", "U", "G!", "FX"]))
        a, b = draw(atom), draw(atom)
        parts.append({"F": f"F {a}", "FF": f"F({a} & F {b})", "U": f"(!{a} U {b})", "G!": f"G !{a}",
                      "FX": f"(F {a} | F {b})"}[kind])
    return " & ".join(parts)


@settings(max_examples=80, deadline=None)
@given(team_tasks(), st.data())
def test_every_completion_order_of_an_admitted_set_stays_satisfiable(task: str, data: st.DataObject) -> None:
    try:
        team = TeamController(task, OBJECTS, REGIONS, ROBOTS)
    except TaskInfeasible:
        return
    for _ in range(data.draw(st.integers(0, 3), label="history")):  # a reachable team state
        robot = data.draw(st.sampled_from(ROBOTS))
        options = [a for a in team.moves(team.holdings, team.robots.index(robot)) if team.admits(
            [TeamAction(robot, a)]).ok]
        if options:
            team.complete(robot, data.draw(st.sampled_from(options)))
    moves = []
    for k, robot in enumerate(ROBOTS):  # one possible action per robot (distinct objects)
        taken = {m.action.obj for m in moves}
        options = [a for a in team.moves(team.holdings, k) if a.obj not in taken]
        if options:
            moves.append(TeamAction(robot, data.draw(st.sampled_from(options))))
    if not team.admits(moves).ok:
        return
    for order in itertools.permutations(moves):
        for length in range(len(order) + 1):
            states, holdings = team.states, team.holdings
            letters = []
            for done in order[:length]:
                letters.append(done.letter)
                states = team.read(states, done.letter)
                holdings = tuple(done.action.obj if (r == done.robot and done.action.kind == "grasp") else
                                 (None if r == done.robot else h) for r, h in zip(team.robots, holdings, strict=True))
            witness = team.witness(states, holdings)
            assert witness is not None and not witness.lasso
            assert holds(team.formula, [*team.word, *letters, *witness.letters], [frozenset()]), (
                task, team.word, letters, witness.letters)


@settings(max_examples=30, deadline=None)
@given(team_tasks())
def test_allocating_to_the_end_writes_an_accepted_word(task: str) -> None:
    try:
        team = TeamController(task, OBJECTS, REGIONS, ROBOTS)
    except TaskInfeasible:
        return
    for _ in range(12):
        if team.satisfied():
            break
        team.allocate(ROBOTS, lambda robot, action: float(ROBOTS.index(robot)))
        assert team.running, team.stuck_reason()
        robot = sorted(team.running)[-1]  # complete the running actions in a fixed, unfavourable order
        team.complete(robot, team.running[robot])
    assert team.satisfied()
    assert holds(team.formula, team.word, [frozenset()])
