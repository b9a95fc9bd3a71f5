"""Fix mode wherever a movable object blocks the way (issue 25): while following informative waypoints and
on a carry, not only at a release spot or on the approach to a grasp.

The worlds are this file's own: two rooms joined by a single 1 m door in a wall, and a movable object m2
that really stands in the door while the robot's prior puts it elsewhere, beyond its 3-σ disk (so neither
the informative planner nor the carry route expects it there).  The range scan recognises it when the
robot comes near; the agent must then move it aside (letters ``{grasp(m2)}, ∅`` the task admits) and go on,
or, when the task forbids touching m2, fail with a reason that names the constraint — never collide.
The blocking test itself is checked against the analytic case of a disk in a door.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rip_opt.agent.routing import blocking_object
from rip_opt.world.scenario import loads_scenario
from rip_opt.world.shapes import CircleObstacle, PolygonObstacle
from rip_opt.world.workspace import Workspace

TWO_ROOMS = """name = "{name}"
[workspace]
boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "wall_low"
vertices = [[5.5, 0.0], [6.0, 0.0], [6.0, 2.5], [5.5, 2.5]]
[[workspace.obstacles]]
name = "wall_high"
vertices = [[5.5, 3.5], [6.0, 3.5], [6.0, 6.0], [5.5, 6.0]]
[[regions]]
name = "l1"
vertices = {region}
[[objects]]
name = "m1"
radius = 0.2
position = {m1}
prior_mean = {m1_prior}
prior_cov = [[0.3, 0.0], [0.0, 0.3]]
[[objects]]
name = "m2"
radius = 0.2
position = [5.75, 3.0]
prior_mean = [4.0, 5.0]
prior_cov = [[0.5, 0.0], [0.0, 0.5]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 2.5
[task]
ltl = "{task}"
[mission]
time_limit = 600.0
"""

DELIVER = "F(grasp(m1) & F release(m1, l1))"


def _world(name: str, far_side_object: bool, task: str = DELIVER) -> str:
    """m1 beyond the door and l1 on the robot's side (the informative waypoints cross the door), or m1 on
    the robot's side and l1 beyond the door (the carry crosses it)."""
    if far_side_object:
        return TWO_ROOMS.format(name=name, m1="[8.5, 3.0]", m1_prior="[8.5, 3.2]", task=task,
                                region="[[0.4, 4.4], [1.6, 4.4], [1.6, 5.6], [0.4, 5.6]]")
    return TWO_ROOMS.format(name=name, m1="[2.5, 3.0]", m1_prior="[2.5, 3.2]", task=task,
                            region="[[8.4, 2.4], [9.6, 2.4], [9.6, 3.6], [8.4, 3.6]]")


def _check_honest(text: str, result: object) -> None:
    from rip_opt.sim.audit import task_accepts, trace_clearance, word_from_trace

    scenario = loads_scenario(text)
    assert result.collision is None, result.summary()  # type: ignore[attr-defined]
    assert trace_clearance(scenario, result) >= 0.0  # type: ignore[arg-type]
    assert word_from_trace(scenario, result) == result.letters  # type: ignore[arg-type, attr-defined]
    if result.success:  # type: ignore[attr-defined]
        assert task_accepts(result.task, result.letters)  # type: ignore[attr-defined]


@pytest.mark.slow
@pytest.mark.parametrize("world", ["sim", "irsim"])
def test_an_object_in_the_door_the_waypoints_cross_is_moved_aside_while_following(world: str) -> None:
    """The plan's waypoints lead through the door to view m1; m2 stops the drive there.  The agent moves m2
    aside during the following (the Fix event's reason names the waypoint) and delivers m1."""
    if world == "irsim":
        pytest.importorskip("irsim")
    from rip_opt.sim import run_mission

    text = _world("door_on_the_way", far_side_object=True)
    result = run_mission(loads_scenario(text), seed=0, world=world)
    assert result.success, result.summary()
    assert [(f.blocker, f.blocked_action) for f in result.fixes] == [("m2", "grasp(m1)")]
    assert "waypoint" in result.fixes[0].reason
    _check_honest(text, result)


@pytest.mark.slow
@pytest.mark.parametrize("world", ["sim", "irsim"])
def test_an_object_in_the_door_of_a_carry_is_seen_by_the_scan_and_moved_aside(world: str) -> None:
    """The carry's footprint route expects the door free (m2's estimate is far away); the scan recognises m2
    in it: the route stops before touching it (no collision) and Fix mode puts m1 down, moves m2 and
    carries m1 on to l1."""
    if world == "irsim":
        pytest.importorskip("irsim")
    from rip_opt.sim import run_mission

    text = _world("door_of_the_carry", far_side_object=False)
    result = run_mission(loads_scenario(text), seed=0, world=world)
    assert result.success, result.summary()
    assert "m2" in {f.blocker for f in result.fixes}
    assert all(f.blocked_action.startswith("release(m1") for f in result.fixes)
    _check_honest(text, result)


@pytest.mark.slow
def test_a_carry_blocked_by_an_object_the_task_forbids_to_touch_fails_naming_the_constraint() -> None:
    """The same carry with ``G !grasp(m2)``: moving m2 would break the task, so the release fails, the reason
    says the task forbids it, and nothing collided on the way."""
    from rip_opt.sim import run_mission

    text = _world("door_forbidden", far_side_object=False, task=f"{DELIVER} & G !grasp(m2)")
    result = run_mission(loads_scenario(text), seed=0)
    assert not result.success
    assert "forbids" in result.reason and "grasp(m2)" in result.reason, result.reason
    _check_honest(text, result)


# ---------------------------------------------------------------- the blocking test, analytic reference
def _door_workspace(gap: float) -> Workspace:
    """A 6 × 4 m room cut by a wall at x ∈ [2.9, 3.1] with a door of width ``gap`` centred at y = 2."""
    text = f"""name = "door"
[workspace]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 4.0], [0.0, 4.0]]
[[workspace.obstacles]]
name = "low"
vertices = [[2.9, 0.0], [3.1, 0.0], [3.1, {2.0 - gap / 2}], [2.9, {2.0 - gap / 2}]]
[[workspace.obstacles]]
name = "high"
vertices = [[2.9, {2.0 + gap / 2}], [3.1, {2.0 + gap / 2}], [3.1, 4.0], [2.9, 4.0]]
[[objects]]
name = "m"
radius = 0.1
position = [5.0, 1.0]
prior_mean = [5.0, 1.0]
prior_cov = [[0.01, 0.0], [0.0, 0.01]]
[robot]
start = [1.0, 2.0, 0.0]
radius = 0.2
v_max = 0.5
omega_max = 1.5
sensing_range = 2.0
[task]
ltl = "F grasp(m)"
"""
    return loads_scenario(text).workspace


@settings(max_examples=40, deadline=None)
@given(gap=st.floats(0.5, 1.6), rho=st.floats(0.05, 0.4), body=st.floats(0.1, 0.45))
def test_a_disk_in_a_door_blocks_exactly_when_the_analytic_gaps_say_so(gap: float, rho: float, body: float) -> None:
    """A disk of radius ρ centred in a door of width g: a body disk of radius b passes the empty door iff
    g > 2b and beside the disk iff (g − 2ρ)/2 > 2b.  So the disk is the blocker iff g > 2b ≥ (g − 2ρ)/2,
    and nothing is returned otherwise (away from the equalities, where rounding decides)."""
    open_door, beside = gap - 2 * body, (gap - 2 * rho) / 2 - 2 * body
    if min(abs(open_door), abs(beside)) < 0.02 or rho >= gap / 2 - 0.02:
        return
    workspace = _door_workspace(gap)
    disk = CircleObstacle("in the door", (3.0, 2.0), rho)
    got = blocking_object(workspace, (), {7: [disk]}, body, np.array([1.0, 2.0]), np.array([5.0, 2.0]))
    expected = 7 if open_door > 0 and beside <= 0 else None
    assert got == expected


def test_only_the_object_that_separates_is_named_and_a_wall_is_never_blamed_on_one() -> None:
    """Two disks, one in the door and one in the room: the one in the door is named even when the other is
    nearer (listed first); a door too narrow for the body is nobody's fault."""
    workspace = _door_workspace(1.0)
    near = CircleObstacle("near", (1.6, 3.0), 0.2)
    in_door = CircleObstacle("door", (3.0, 2.0), 0.3)
    start, goal = np.array([1.0, 2.0]), np.array([5.0, 2.0])
    assert blocking_object(workspace, (), {1: [near], 2: [in_door]}, 0.25, start, goal) == 2
    wall = PolygonObstacle("plug", ((2.8, 1.0), (3.2, 1.0), (3.2, 3.0), (2.8, 3.0)))
    assert blocking_object(workspace, (wall,), {1: [near], 2: [in_door]}, 0.25, start, goal) is None
    assert blocking_object(workspace, (), {1: [near]}, 0.6, start, goal) is None


WRONG_PRIOR = """name = "wrong_prior"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "block"
vertices = [[3.5, 2.0], [4.5, 2.0], [4.5, 4.0], [3.5, 4.0]]
[[regions]]
name = "l1"
vertices = [[0.4, 4.4], [1.6, 4.4], [1.6, 5.6], [0.4, 5.6]]
[[objects]]
name = "m1"
radius = 0.2
position = [2.5, 1.0]
prior_mean = [6.5, 4.5]
prior_cov = [[0.2, 0.0], [0.0, 0.2]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 2.5
[task]
ltl = "F(grasp(m1) & F release(m1, l1))"
[mission]
time_limit = 600.0
"""


def test_a_prior_far_off_that_a_first_reading_pulls_into_a_wall_is_read_again_not_given_up() -> None:
    """m1's prior is 5 m (8 σ) from the truth; the first reading pulls the posterior between them, inside the
    block, where no grasp point is free.  The agent reads the camera again in place (the prior's weight is
    fixed, the readings' grows) until the estimate leaves the block, then localises and delivers m1."""
    from rip_opt.sim import run_mission

    result = run_mission(loads_scenario(WRONG_PRIOR), seed=0)
    assert result.success, result.summary()
    _check_honest(WRONG_PRIOR, result)


@pytest.mark.slow
def test_a_blocker_seen_only_by_the_scan_is_looked_at_before_it_is_grasped() -> None:
    """hidden_blocker seed 11: Fix mode must grasp m2, whose prior is beyond its 3-σ disk; planning from the
    belief alone fails (the camera never saw m2 where the prior put it).  The agent looks with the camera
    where the scan saw m2 first, and the mission succeeds."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, trace_clearance, word_from_trace
    from rip_opt.sweep.hard_worlds import hard_mission

    scenario = hard_mission("hidden_blocker", 11)
    result = run_mission(scenario, seed=11)
    assert result.success, result.summary()
    assert any("the scan saw m2" in note for note in result.notes)
    assert task_accepts(result.task, result.letters) and word_from_trace(scenario, result) == result.letters
    assert trace_clearance(scenario, result) >= 0.0
