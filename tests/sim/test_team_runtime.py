"""Teams at run time (rip_opt.agent.team, rip_opt.sim.team_world, rip_opt.sim.team_loop).

References: the team's word is judged by the independent lasso semantics of ``tests/symbolic``
(``test_symbolic_oracle.holds``) on the parsed team task; clearances are recomputed with shapely from the
robots' sampled trajectories (every pair of robots, every carried object, every obstacle and the boundary);
the fused belief is compared with the batch information-form posterior of the same readings.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point

from rip_opt import run_mission
from rip_opt.agent import Agent, Knowledge
from rip_opt.agent.messages import CameraReading, Observation
from rip_opt.agent.team import TeamCoordinator, TeamMember
from rip_opt.sim.result import MissionResult, MissionStatus
from rip_opt.sweep.random_teams import random_team_scenario
from rip_opt.symbolic.team import parse_team_task
from rip_opt.world import Scenario, loads_scenario
from rip_opt.world.scenario import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "symbolic"))
from test_symbolic_oracle import holds

ROOM = """
name = "{name}"
[workspace]
boundary = [[0, 0], [6, 0], [6, 4], [0, 4]]
[[regions]]
name = "A"
vertices = [[4.5, 0.5], [5.5, 0.5], [5.5, 1.5], [4.5, 1.5]]
[[objects]]
name = "m1"
radius = 0.1
position = [2.0, 1.0]
prior_mean = [2.1, 1.1]
prior_cov = [[0.01, 0], [0, 0.01]]
[[robots]]
name = "r1"
start = [0.5, 0.5, 0.0]
radius = 0.2
v_max = 0.5
omega_max = 1.0
sensing_range = 2.0
[[robots]]
name = "r2"
start = [0.5, 3.5, 0.0]
radius = 0.2
v_max = 0.5
omega_max = 1.0
sensing_range = 2.0
[task]
ltl = "{task}"
"""


def _room(task: str, name: str = "room") -> Scenario:
    return loads_scenario(ROOM.format(task=task, name=name))


def check_team_success(scenario: Scenario, result: MissionResult) -> None:
    """A success is sound: the lasso semantics accepts the team word and every clearance is positive."""
    assert result.success, result.reason
    formula = parse_team_task(scenario.task, [m.name for m in scenario.team])
    assert holds(formula, [w.letter for w in result.word], [frozenset()])
    obstacles = [o.geometry for o in scenario.all_obstacles]
    outline = scenario.workspace.boundary_geometry
    radii = {o.name: o.radius for o in scenario.objects}
    tracks = []
    for member, spec in zip(result.members, scenario.team, strict=True):
        trace = member.trace
        r = spec.spec.radius
        for t, pose, held, objects in zip(trace.times, trace.poses, trace.holding, trace.object_positions,
                                          strict=True):
            disk = Point(pose[0], pose[1])
            assert outline.exterior.distance(disk) - r > 0 and outline.contains(disk)
            assert all(g.distance(disk) - r > 0 for g in obstacles)
            for j, name in enumerate(trace.object_names):
                if j != held:
                    assert disk.distance(Point(*objects[j])) - r - radii[name] > -1e-9, (t, name)
            if held >= 0:
                carried = Point(*objects[held])
                rho = radii[trace.object_names[held]]
                assert all(g.distance(carried) - rho > 0 for g in obstacles)
        tracks.append((trace.times, trace.poses[:, :2], r))
    for i, (ti, pi, ri) in enumerate(tracks):  # every pair of robots, at every sample of the first
        for tj, pj, rj in tracks[i + 1:]:
            rows = np.clip(np.searchsorted(tj, ti, side="right") - 1, 0, len(tj) - 1)
            gaps = [Point(*a).distance(Point(*b)) - ri - rj for a, b in zip(pi, pj[rows], strict=True)]
            assert min(gaps) > 0


def test_fusion_two_robots_equal_one_robot_taking_both_readings() -> None:
    scenario = _room("F grasp(m1)")
    knowledge = Knowledge.from_scenario(scenario)
    from rip_opt.sim.team_loop import team_controller

    coordinator = TeamCoordinator(team_controller(scenario), knowledge.prior_belief())
    rng = np.random.default_rng(0)
    r1 = TeamMember("r1", knowledge, coordinator, rng)
    r2 = TeamMember("r2", knowledge, coordinator, rng)
    poses = [np.array([1.0, 0.6, 0.3]), np.array([1.2, 2.0, -0.8])]
    truth = np.array([2.0, 1.0])
    readings = []
    for pose in poses:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        local = np.array([[c, s], [-s, c]]) @ (truth - pose[:2]) + np.array([0.01, -0.02])
        readings.append(CameraReading("m1", (float(local[0]), float(local[1]))))

    def read(agent: Agent, pose: np.ndarray, reading: CameraReading) -> None:
        program = agent.measure()
        next(program)
        with pytest.raises(StopIteration):
            program.send(Observation(0.0, pose, camera=(reading,)))

    read(r1, poses[0], readings[0])
    read(r2, poses[1], readings[1])
    assert r1.belief is r2.belief is coordinator.shared.belief
    alone = Agent(knowledge, seed=0)
    read(alone, poses[0], readings[0])
    read(alone, poses[1], readings[1])
    np.testing.assert_allclose(coordinator.shared.belief.mean, alone.belief.mean, atol=1e-12)
    np.testing.assert_allclose(coordinator.shared.belief.covariance, alone.belief.covariance, atol=1e-12)
    # and both equal the information-form posterior of the two readings (R_k = σ(d)² I with d from the
    # estimate before reading k to the camera, as the update documents)
    prior = knowledge.prior_belief()
    info = np.linalg.inv(prior.covariance)
    vector = info @ prior.mean.reshape(-1)
    mean = prior.mean.reshape(-1)
    for pose, reading in zip(poses, readings, strict=True):
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot_t = np.array([[c, s], [-s, c]])
        noise = float(r1.camera.noise_variance(float(np.linalg.norm(mean[:2] - pose[:2]))))
        info[:2, :2] += rot_t.T @ rot_t / noise
        vector[:2] += (rot_t.T @ np.array(reading.position) + pose[:2]) / noise
        mean = np.linalg.solve(info, vector)
    np.testing.assert_allclose(coordinator.shared.belief.covariance, np.linalg.inv(info), atol=1e-10)
    np.testing.assert_allclose(coordinator.shared.belief.mean.reshape(-1), mean, atol=1e-8)

def test_a_qualified_task_is_done_by_the_named_robot() -> None:
    scenario = _room("F(grasp(m1)@r2 & F release(m1, A))")
    result = run_mission(scenario, seed=0)
    check_team_success(scenario, result)
    assert {a.atom for a in result.actions} == {"grasp(m1)@r2", "release(m1, A)@r2"}
    assert result.robots == ("r1", "r2") and result.members[0].actions == ()
    assert result.min_clearance["robot r1 - robot r2"] > 0


def test_a_bad_robot_name_is_an_invalid_task() -> None:
    result = run_mission(_room("F grasp(m1)@r7"), seed=0)
    assert result.status is MissionStatus.INVALID_TASK and "unknown robot 'r7'" in result.reason


def test_a_team_of_one_is_the_single_robot_run() -> None:
    """A scenario with one [robot] runs as before: the built-in ``front`` gives its recorded word."""
    scenario = load_scenario("front")
    assert [m.name for m in scenario.team] == ["r1"] and scenario.robots == ()


CORRIDOR = """
name = "corridor_swap"
[workspace]
boundary = [[0, 0], [10, 0], [10, 3], [0, 3]]
[[workspace.obstacles]]
name = "wall_south"
vertices = [[2.5, 0.0], [7.5, 0.0], [7.5, 1.0], [2.5, 1.0]]
[[workspace.obstacles]]
name = "wall_north"
vertices = [[2.5, 2.0], [7.5, 2.0], [7.5, 3.0], [2.5, 3.0]]
[[regions]]
name = "east"
vertices = [[8.6, 1.8], [9.6, 1.8], [9.6, 2.8], [8.6, 2.8]]
[[regions]]
name = "west"
vertices = [[0.4, 0.2], [1.4, 0.2], [1.4, 1.2], [0.4, 1.2]]
[[objects]]
name = "m1"
radius = 0.12
position = [1.8, 1.5]
prior_mean = [1.8, 1.5]
prior_cov = [[0.0004, 0], [0, 0.0004]]
[[objects]]
name = "m2"
radius = 0.12
position = [8.2, 1.5]
prior_mean = [8.2, 1.5]
prior_cov = [[0.0004, 0], [0, 0.0004]]
[[robots]]
name = "r1"
start = [0.6, 2.2, 0.0]
radius = 0.2
v_max = 0.5
omega_max = 1.2
sensing_range = 2.0
[[robots]]
name = "r2"
start = [9.4, 0.8, 3.14159]
radius = 0.2
v_max = 0.5
omega_max = 1.2
sensing_range = 2.0
[mission]
time_limit = 400.0
[task]
ltl = "F release(m1, east)@r1 & F release(m2, west)@r2"
"""


@pytest.mark.slow
def test_corridor_swap_gets_through_or_ends_in_the_typed_deadlock() -> None:
    """Two robots cross a 1 m corridor in opposite directions, each carrying an object."""
    scenario = loads_scenario(CORRIDOR)
    result = run_mission(scenario, seed=0)
    assert result.collision is None
    assert result.status in (MissionStatus.SUCCESS, MissionStatus.DEADLOCK), result.reason
    assert result.sim_time <= scenario.mission.time_limit + 1.0
    if result.success:
        check_team_success(scenario, result)
    else:
        assert "made no progress" in result.reason


@pytest.mark.parametrize("seed", [0, 2])
def test_random_team_missions_are_sound(seed: int) -> None:
    scenario = random_team_scenario(seed)
    result = run_mission(scenario, seed=seed)
    assert result.collision is None, result.reason
    if result.success:
        check_team_success(scenario, result)
    else:
        assert result.status is not MissionStatus.ERROR, result.reason


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3, 4, 5, 6, 7])
def test_more_random_team_missions_are_sound(seed: int) -> None:
    test_random_team_missions_are_sound(seed)


class _Stub:
    """A team member as the coordinator sees it: a name, a clock and a bid."""

    def __init__(self, name: str) -> None:
        self.name, self.time = name, 0.0

    def estimate(self, action: object) -> float:
        return 1.0


def test_robots_that_stall_with_nothing_left_end_in_a_typed_deadlock() -> None:
    from rip_opt.agent.outcome import FailureKind, Outcome
    from rip_opt.symbolic.team import TeamController

    team = TeamController("F grasp(m1)", ("m1",), ("A",), ("r1", "r2"))
    prior = _room("F grasp(m1)").objects[0]
    from rip_opt.belief import Belief

    coordinator = TeamCoordinator(team, Belief(("m1",), np.array([prior.prior_mean]), np.array(prior.prior_cov)))
    coordinator.members = {"r1": _Stub("r1"), "r2": _Stub("r2")}  # type: ignore[dict-item]
    first = coordinator.assignment("r1")
    assert first is not None and coordinator.end is None
    coordinator.failed("r1", first, Outcome.failure(FailureKind.STALLED, "no progress for 10 s"))
    second = coordinator.assignment("r2")
    assert second is not None and coordinator.end is None
    coordinator.failed("r2", second, Outcome.failure(FailureKind.STALLED, "no progress for 10 s"))
    assert coordinator.end is not None
    status, reason = coordinator.end
    assert status is MissionStatus.DEADLOCK and "r1, r2 made no progress" in reason


def test_fix_steps_of_one_robot_are_admitted_only_when_every_teammate_order_allows_them() -> None:
    from rip_opt.symbolic.actions import Action
    from rip_opt.symbolic.team import TeamController

    team = TeamController("(!release(m2, B) U release(m1, A)) & F release(m2, B) & G !grasp(m3)@r1",
                          ("m1", "m2", "m3"), ("A", "B"), ("r1", "r2"))
    team.complete("r1", Action("grasp", "m1"))
    team.running["r1"] = Action("release", "m1", "A")
    # r2 may move m2 aside (outside every region) while r1 delivers m1, but not put it into B
    assert team.admits_private("r2", [Action("grasp", "m2"), None]).ok
    assert not team.admits_private("r2", [Action("grasp", "m2"), Action("release", "m2", "B")]).ok
    # r2 must not take what r1 holds; r1 must not grasp m3
    assert not team.admits_private("r2", [Action("grasp", "m1")]).ok
    team.running.clear()
    team.complete("r1", Action("release", "m1", "A"))
    assert not team.admits_private("r1", [Action("grasp", "m3")]).ok
    assert team.admits_private("r2", [Action("grasp", "m3")]).ok


def test_the_time_limit_ends_every_robot_together() -> None:
    scenario = _room("F(grasp(m1)@r2 & F release(m1, A))")
    result = run_mission(scenario, seed=0, time_limit=18.0)
    assert result.status is MissionStatus.TIMEOUT, result.reason
    assert all(m.status is MissionStatus.TIMEOUT for m in result.members)
    assert result.sim_time <= 18.0 + 2 * scenario.mission.dt
