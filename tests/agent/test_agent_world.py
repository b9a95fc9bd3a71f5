"""The agent runs on observations alone: a world written here, whose truth differs from the agent's knowledge.

``ScriptedWorld`` is a world of this file's own (not the built-in one): straight-line Euler integration, a
range sensor that sees nothing (an empty room), noise-free camera readings of the true centres within
range, and a gripper that closes on an object within the grasp tolerance.  Its truth is changed in
controlled ways against the :class:`Knowledge` the agent gets — an object away from its prior mean, an
object that is not there at all, a gripper that never closes, a release that does not land where the
robot believes — and the result must follow the truth: success exactly when the world's own record agrees.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from shapely.geometry import Point

from rip_opt.agent import Agent, Command, Grasp, GripperResult, Knowledge, Observation, Scan
from rip_opt.agent.messages import CameraReading
from rip_opt.errors import ScenarioError
from rip_opt.sim.loop import run_agent
from rip_opt.sim.result import Collision
from rip_opt.sim.world import GripperEvent, GripperEventKind, WorldAudit
from rip_opt.world.scenario import loads_scenario

ROOM = """name = "room"
[workspace]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 6.0], [0.0, 6.0]]
[[regions]]
name = "l1"
vertices = [[0.4, 4.4], [1.6, 4.4], [1.6, 5.6], [0.4, 5.6]]
[[objects]]
name = "m1"
radius = 0.2
position = [4.5, 4.0]
prior_mean = [4.5, 4.0]
prior_cov = [[0.2, 0.0], [0.0, 0.2]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "F(grasp(m1) & F release(m1, l1))"
[mission]
time_limit = 300.0
"""


class ScriptedWorld:
    """A small world of its own (module docstring); ``truth`` maps object names to their true centres."""

    name = "scripted"

    def __init__(self, truth: dict[str, tuple[float, float]], radii: dict[str, float], robot_radius: float,
                 start: tuple[float, float, float], sensing_range: float, regions: dict[str, object],
                 grasp_tolerance: float = 0.3, gripper_works: bool = True, release_shift: float = 0.0) -> None:
        self.truth = {k: np.array(v, dtype=float) for k, v in truth.items()}
        self.radii = radii
        self.r = robot_radius
        self.start = np.array(start, dtype=float)
        self.range = sensing_range
        self.regions = regions
        self.tolerance = grasp_tolerance
        self.gripper_works = gripper_works
        self.release_shift = release_shift
        self.readings_asked = 0

    def reset(self, seed: object) -> Observation:
        self.pose = self.start.copy()
        self.time = 0.0
        self.holding: str | None = None
        self.gripper = GripperResult.NONE
        self.events: list[GripperEvent] = []
        self.samples = [(0.0, self.pose.copy(), dict(self.truth))]
        return self._observe(())

    def _contact(self, name: str) -> np.ndarray:
        return self.pose[:2] + (self.r + self.radii[name]) * np.array([math.cos(self.pose[2]), math.sin(self.pose[2])])

    def step(self, command: Command, dt: float) -> Observation:
        if isinstance(command.gripper, Grasp):
            name = command.gripper.name
            contact = self._contact(name)
            reach = np.linalg.norm(self.truth[name] - contact)
            if self.gripper_works and self.holding is None and reach <= self.tolerance:
                self.holding, self.gripper = name, GripperResult.GRASPED
                self.truth[name] = contact
                self.events.append(GripperEvent(self.time, GripperEventKind.GRASPED, name, tuple(contact)))
            else:
                self.gripper = GripperResult.MISSED
        elif command.gripper is not None and self.holding is not None:
            name, self.holding = self.holding, None
            self.truth[name] = self.truth[name] + np.array([self.release_shift, 0.0])
            p = Point(*self.truth[name])
            region = next((k for k, g in self.regions.items() if g.covers(p)), None)  # type: ignore[attr-defined]
            self.gripper = GripperResult.RELEASED
            self.events.append(GripperEvent(self.time, GripperEventKind.RELEASED, name, tuple(self.truth[name]),
                                            region))
        readings: tuple[CameraReading, ...] = ()
        if command.read_camera:
            self.readings_asked += 1
            c, s = math.cos(self.pose[2]), math.sin(self.pose[2])
            seen = []
            for name, p in self.truth.items():
                d = p - self.pose[:2]
                if name != self.holding and np.linalg.norm(d) <= self.range:
                    seen.append(CameraReading(name, (float(c * d[0] + s * d[1]), float(-s * d[0] + c * d[1]))))
            readings = tuple(seen)
        if dt > 0:
            x, y, psi = self.pose
            self.pose = np.array([x + command.v * dt * math.cos(psi), y + command.v * dt * math.sin(psi),
                                  math.atan2(math.sin(psi + command.omega * dt), math.cos(psi + command.omega * dt))])
            self.time += dt
            if self.holding is not None:
                self.truth[self.holding] = self._contact(self.holding)
            self.samples.append((self.time, self.pose.copy(), dict(self.truth)))
        return self._observe(readings)

    def _observe(self, readings: tuple[CameraReading, ...]) -> Observation:
        n = 36
        scan = Scan(self.pose[2] + np.arange(n) * 2 * math.pi / n, np.full(n, self.range), np.full(n, -1), self.range)
        return Observation(self.time, self.pose.copy(), scan, (), readings, self.holding, self.gripper)

    def collision(self) -> Collision | None:
        return None

    def audit(self) -> WorldAudit:
        names = tuple(self.truth)
        times = np.array([t for t, _, _ in self.samples])
        poses = np.array([p for _, p, _ in self.samples])
        objects = np.array([[truth[k] for k in names] for _, _, truth in self.samples])
        return WorldAudit(self.name, None, {}, times, poses, np.full(len(times), -1), objects, names,
                          tuple(self.events))

    def close(self) -> None:
        pass


def _run(truth: dict[str, tuple[float, float]], **world: object):
    scenario = loads_scenario(ROOM)
    knowledge = Knowledge.from_scenario(scenario)
    regions = {r.name: r.geometry for r in scenario.workspace.regions}
    scripted = ScriptedWorld(truth, {"m1": 0.2}, 0.25, tuple(scenario.robot.start_pose), 3.0, regions, **world)
    result = run_agent(Agent(knowledge, seed=0), scripted, 0, "room", 0)
    return result, scripted


def test_knowledge_holds_nothing_of_the_truth() -> None:
    scenario = loads_scenario(ROOM.replace("position = [4.5, 4.0]", "position = [4.9, 3.7]"))
    knowledge = Knowledge.from_scenario(scenario)
    fields = {f.name for f in dataclasses.fields(knowledge)}
    fields |= {f.name for f in dataclasses.fields(knowledge.objects[0])}
    assert not fields & {"unknown_obstacles", "true_position", "position"}
    assert knowledge.objects[0].prior_mean == (4.5, 4.0)
    assert (4.9, 3.7) not in [tuple(o.prior_mean) for o in knowledge.objects]


def test_the_agent_localises_an_object_away_from_its_prior_and_the_world_agrees() -> None:
    result, world = _run({"m1": (4.85, 3.7)})
    assert result.success, result.summary()
    assert world.readings_asked > 0
    assert [e.kind for e in world.events] == [GripperEventKind.GRASPED, GripperEventKind.RELEASED]
    assert world.events[-1].region == "l1"
    grasp = result.actions[0]
    assert grasp.estimate_at_grasp is not None
    # noise-free readings pull the estimate from the prior (0.46 m off) onto the truth, up to the prior's weight
    error = np.linalg.norm(np.subtract(grasp.estimate_at_grasp.mean, (4.85, 3.7)))
    assert error < 0.01 * np.linalg.norm(np.subtract((4.5, 4.0), (4.85, 3.7)))
    assert grasp.truth_in_3sigma is True


def test_an_object_that_is_not_there_is_never_a_success() -> None:
    result, world = _run({"m1": (5.6, 0.4)})  # far from the prior, out of every planned view
    assert not result.success
    assert result.status in ("infeasible", "timeout"), result.summary()
    assert "m1" in result.reason
    assert not world.events or all(e.kind is not GripperEventKind.RELEASED for e in world.events)


def test_a_gripper_that_never_closes_is_reported_not_hidden() -> None:
    result, world = _run({"m1": (4.5, 4.0)}, gripper_works=False)
    assert not result.success
    assert "closed on nothing" in result.reason
    assert not any(e.kind is GripperEventKind.GRASPED for e in world.events)


def test_a_release_that_lands_outside_the_region_is_caught_by_the_worlds_record() -> None:
    """The robot believes m1 lands in l1; the world moves it 2 m on release.  The word the robot reports
    says release(m1, l1), the world's record says the put-down was outside every region: no success."""
    result, world = _run({"m1": (4.5, 4.0)}, release_shift=2.0)
    assert world.events[-1].kind is GripperEventKind.RELEASED and world.events[-1].region is None
    assert not result.success
    assert result.status == "word_rejected"
    assert "world's record" in result.reason


@pytest.mark.parametrize("bad", [{"time": math.nan}, {"pose": [0.0, math.inf, 0.0]}, {"pose": [1.0, 2.0]}])
def test_malformed_observations_are_refused(bad: dict[str, object]) -> None:
    from rip_opt.agent import MessageError

    args = {"time": 0.0, "pose": [0.0, 0.0, 0.0], **bad}
    with pytest.raises(MessageError):
        Observation(args["time"], np.asarray(args["pose"], dtype=float))  # type: ignore[arg-type]


def test_the_trace_ends_in_the_state_the_word_claims_after_the_last_grasp() -> None:
    """``F grasp(m1)`` is done the instant the gripper closes, with no motion after it: the last sample of the
    trace holds m1 (before, the trace ended one state short, holding nothing), and the trace alone rebuilds
    the word."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import word_from_trace

    scenario = loads_scenario(ROOM.replace('ltl = "F(grasp(m1) & F release(m1, l1))"', 'ltl = "F grasp(m1)"'))
    result = run_mission(scenario, seed=0)
    assert result.success, result.summary()
    assert result.trace.holding[-1] == scenario.object_names.index("m1")
    assert result.trace.times[-1] == pytest.approx(result.actions[-1].end_time)
    assert word_from_trace(scenario, result) == result.letters == (frozenset({"grasp(m1)"}),)


TWO_IN_ONE_BIN = """name = "two_in_one_bin"
[workspace]
boundary = [[0.0, 0.0], [7.0, 0.0], [7.0, 6.0], [0.0, 6.0]]
[[regions]]
name = "bin"
vertices = [[0.3, 3.6], [2.4, 3.6], [2.4, 5.7], [0.3, 5.7]]
[[objects]]
name = "a"
radius = 0.2
position = [5.0, 1.2]
prior_mean = [5.0, 1.2]
prior_cov = [[0.01, 0.0], [0.0, 0.01]]
[[objects]]
name = "b"
radius = 0.2
position = [5.5, 4.5]
prior_mean = [5.5, 4.5]
prior_cov = [[0.01, 0.0], [0.0, 0.01]]
[robot]
start = [3.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "F(grasp(a) & F(release(a, bin) & F(grasp(b) & F release(b, bin))))"
"""


def test_fix_mode_keeps_an_object_already_delivered_to_a_roomy_region() -> None:
    """Two objects for one roomy bin: the second release finds the first at the bin's centroid.  Fix mode must
    not take the delivered object back out (the word would still be accepted, but no user wants it): it
    releases the second elsewhere in the bin, and both end inside it."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import word_from_trace

    scenario = loads_scenario(TWO_IN_ONE_BIN)
    result = run_mission(scenario, seed=0)
    assert result.success, result.summary()
    assert not [f for f in result.fixes if f.blocker == "a"], result.summary()
    assert word_from_trace(scenario, result) == result.letters
    bin_ = scenario.workspace.region("bin").geometry
    for name in ("a", "b"):
        x, y = result.trace.object_positions[-1, scenario.object_names.index(name)]
        assert bin_.covers(Point(float(x), float(y))), name


DOORWAY = """name = "doorway"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 5.0], [0.0, 5.0]]
[[workspace.obstacles]]
name = "wall_south"
vertices = [[3.9, 0.0], [4.1, 0.0], [4.1, 2.05], [3.9, 2.05]]
[[workspace.obstacles]]
name = "wall_north"
vertices = [[3.9, 2.95], [4.1, 2.95], [4.1, 5.0], [3.9, 5.0]]
[[regions]]
name = "l1"
vertices = [[0.4, 3.6], [1.6, 3.6], [1.6, 4.6], [0.4, 4.6]]
[[objects]]
name = "m1"
radius = 0.2
position = [6.4, 2.8]
prior_mean = [6.5, 2.5]
prior_cov = [[0.1, 0.0], [0.0, 0.1]]
[[objects]]
name = "m2"
radius = 0.2
position = [4.0, 2.5]
prior_mean = [4.0, 2.5]
prior_cov = [[0.0001, 0.0], [0.0, 0.0001]]
[robot]
start = [1.0, 2.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 2.5
[task]
ltl = "F(grasp(m1) & F release(m1, l1))"
"""


def test_a_movable_object_in_the_only_doorway_is_moved_aside_not_certified_as_a_wall() -> None:
    """m2 plugs the only door (0.9 m) to m1's room: the task is feasible by moving m2 first.  The plan with
    the objects as obstacles finds nothing; the agent clears the way (grasp(m2), put it down off the way:
    letters of the word the task admits) and then localises and delivers m1."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, word_from_trace

    scenario = loads_scenario(DOORWAY)
    result = run_mission(scenario, seed=0)
    assert result.success, result.summary()
    assert [f.blocker for f in result.fixes] == ["m2"] and result.fixes[0].blocked_action == "grasp(m1)"
    assert task_accepts(result.task, result.letters)
    assert word_from_trace(scenario, result) == result.letters
    assert "certified" not in result.reason


def test_a_blocker_the_task_forbids_to_move_is_named_with_the_assumption() -> None:
    """The same door with ``G !grasp(m2)``: moving m2 would break the task, so the mission fails, and the reason
    names the constraint and says the verdict assumes m2 where it is (never a bare "certified impossible")."""
    from rip_opt.sim import run_mission

    scenario = loads_scenario(DOORWAY.replace('ltl = "F(grasp(m1) & F release(m1, l1))"',
                                              'ltl = "F(grasp(m1) & F release(m1, l1)) & G !grasp(m2)"'))
    result = run_mission(scenario, seed=0)
    assert not result.success
    assert "m2 where it is" in result.reason and "forbids" in result.reason, result.reason
    assert not result.fixes


def test_the_result_reports_the_compute_of_each_control_period_and_the_pauses_to_plan() -> None:
    """Latency in the result (issue 31): the agent times every call, keeps planning calls (and the other work
    done with the robot stopped) apart as pauses, and the summary gives median, p99 and max against the
    budget dt / 2."""
    from rip_opt.agent.records import Latency

    result, _ = _run({"m1": (4.85, 3.7)})
    latency = result.latency
    assert latency is not None and latency.periods > 100
    assert 0.0 < latency.p50 <= latency.p99 <= latency.max
    assert latency.budget == pytest.approx(0.025)
    assert all(p.duration > 0 for p in result.pauses)
    planning = [p for p in result.pauses if "informative planning" in p.what]
    assert planning and len(planning) <= sum(len(a.plans) for a in result.actions)
    # the other pauses are declared work with the robot stopped (docs/concepts/agent-and-worlds.md#latency-and-pauses)
    kinds = {"informative planning", "release spot", "route around the obstacles", "footprint route", "put-aside spot",
             "grasp stance", "computing with the robot stopped"}
    assert all(w.split(" (")[0] in kinds for p in result.pauses for w in p.what.split("; "))
    assert "compute per control period" in result.summary()
    exact = Latency.of([0.001 * k for k in range(1, 101)], 0.05)
    assert (exact.p50, exact.max, exact.over_budget) == (pytest.approx(0.0505, abs=6e-4), 0.1, 50)


@pytest.mark.slow
def test_the_grasp_stance_leaves_room_to_turn_with_the_object() -> None:
    """A random rearrangement (generator seed 1004) where m3 lies next to m1: from the grasp point nearest the
    robot, the first turn with m3 swept it into m1 (a collision, honestly reported).  The stance is now taken
    where the disk the held object sweeps, ``r + 2ρ + m``, is clear of the map and the other estimates."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, trace_clearance
    from rip_opt.sweep.random_tasks import soundness_mission

    mission = soundness_mission("rearrangement", 1004)
    result = run_mission(mission.scenario, seed=1004)
    assert result.collision is None and result.success, result.summary()
    assert trace_clearance(mission.scenario, result) >= 0.0
    assert task_accepts(result.task, result.letters)


TINY_REGION = """name = "tiny_region"
[workspace]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0]]
[[regions]]
name = "bin"
vertices = [[4.2, 3.2], [5.4, 3.2], [5.4, 4.4], [4.2, 4.4]]
[[regions]]
name = "tiny"
vertices = [[1.9, 3.1], [2.16, 3.1], [2.16, 3.36], [1.9, 3.36]]
[[objects]]
name = "b"
radius = 0.1
position = [3.5, 1.2]
prior_mean = [3.5, 1.2]
prior_cov = [[0.001, 0.0], [0.0, 0.001]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "F(grasp(b) & F release(b, tiny))"
"""


@pytest.mark.slow
@pytest.mark.parametrize("task", ["F(grasp(b) & F release(b, tiny))", "G F release(b, bin) & G F release(b, tiny)"])
def test_a_region_the_loader_accepts_is_one_a_release_hits(task: str) -> None:
    """A 0.26 m square region, smaller than the robot's reach (r + ρ = 0.35 m): the loader accepts it (one
    definition of "fits": a spot whose disk is free with a free stance at r + ρ), and the release puts the
    object's centre in it from such a stance (driving to the spot and turning in place cannot)."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, word_from_trace

    scenario = loads_scenario(TINY_REGION.replace('ltl = "F(grasp(b) & F release(b, tiny))"', f'ltl = "{task}"'))
    result = run_mission(scenario, seed=0)
    assert result.success, result.summary()
    assert task_accepts(result.task, result.letters)
    assert word_from_trace(scenario, result) == result.letters


def test_a_region_no_object_can_be_released_in_is_refused_with_the_numbers() -> None:
    """A region at the end of a 0.3 m slot: the object's disk fits there, but no robot stance at r + ρ = 0.35 m
    from any of its spots is free (the robot's centre stays 0.9 m away at the slot's mouth), so no release
    can hit it: the loader refuses it and says why."""
    text = TINY_REGION.replace("[[regions]]", """[[workspace.obstacles]]
name = "below"
vertices = [[1.5, 2.7], [2.8, 2.7], [2.8, 3.0], [1.5, 3.0]]
[[workspace.obstacles]]
name = "above"
vertices = [[1.5, 3.3], [2.8, 3.3], [2.8, 3.6], [1.5, 3.6]]
[[workspace.obstacles]]
name = "cap"
vertices = [[2.5, 3.0], [2.8, 3.0], [2.8, 3.3], [2.5, 3.3]]
[[regions]]""", 1)
    text = text.replace("vertices = [[1.9, 3.1], [2.16, 3.1], [2.16, 3.36], [1.9, 3.36]]",
                        "vertices = [[2.2, 3.02], [2.45, 3.02], [2.45, 3.28], [2.2, 3.28]]")
    with pytest.raises(ScenarioError, match=r"no object can be released inside it.*radius 0.1 m.*radius 0.25 m"):
        loads_scenario(text)


@pytest.mark.slow
def test_a_movable_object_that_stops_the_approach_to_a_grasp_is_moved_aside() -> None:
    """The soundness study's corridor world, seed 20: m1 is in view through the corridor (the informative plan
    succeeds), but m2 inside the corridor stops the drive to m1's grasp point and no route passes it.  Before,
    the grasp failed 'could not reach the grasp point'; now the agent clears the way once (Fix mode) and goes
    on."""
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, word_from_trace
    from rip_opt.sweep.hard_worlds import hard_mission

    scenario = hard_mission("corridor", 20)
    result = run_mission(scenario, seed=20)
    assert result.success, result.summary()
    assert [(f.blocker, f.blocked_action) for f in result.fixes] == [("m2", "grasp(m1)")]
    assert task_accepts(result.task, result.letters) and word_from_trace(scenario, result) == result.letters
