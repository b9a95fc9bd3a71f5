"""The robot's side of the architecture: an :class:`Agent` maps each :class:`Observation` to a :class:`Command`.

The agent is built from :class:`~rip_opt.agent.knowledge.Knowledge` (what the robot is given) and never reads
the truth (docs/concepts/agent-and-worlds.md#the-agent).  It holds the belief, the sensed map, the symbolic
controller, the informative planner, the reactive controller with its safety filter, replanning, Fix mode,
the action log and the executed word.

Loop (the paper's hybrid architecture): the symbolic controller issues an action; ``grasp(i)`` asks the
informative planner (tree, then the CasADi refinement) for waypoints, follows them with the reactive
controller (:mod:`rip_opt.agent.following`: camera readings fused at every waypoint, the three replanning
conditions of paper §VI-B), and finally drives to the grasp point ``x*`` and closes the gripper when
``det Σ_i ≤ ε``; the world says whether it closed on the object.  ``release(i, ℓ)`` carries the combined
disk to the region's centroid (or, when the disk does not fit there, to a free spot that puts the object's
centre in the region), runs Fix mode (:mod:`rip_opt.agent.fix_mode`) when another movable object occupies
the release spot or stops the progress, and opens the gripper (the released object's position becomes
known).  Every failure is reported to the symbolic controller, which tries another action or declares the
task infeasible.

The behaviour is written as generators: a primitive that needs the world yields a :class:`Command` and
receives the next :class:`Observation` (``yield from`` composes them), so the whole mission is one coroutine
that :meth:`Agent.step` advances by one command.  A moving command lasts one control period
(``mission.dt``); gripper and camera requests are instantaneous (duration 0).

Reading choices (documented here, also in the closing notes):

* The camera reads at the waypoints only (paper §VI-B); the online filter evaluates ``R_i`` at the
  current mean (Assumption 1); the offline statistic for the check at waypoint ``w(k)`` is
  ``Σ_offline(k+1)``, the covariance the plan expected after measuring at ``w(k)``.
* The range scan is taken in while the reactive controller drives (each control period of a drive or a
  carry route); turning in place and backing off after a release use no scan.
* Fix mode follows the paper's rearrangement run: the held object is put down at ``x**`` (off the
  path), the blocker is grasped (localised first if needed) and carried to ``x***``, then the held
  object is grasped again and the release resumes.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import math
import time
from collections import deque
from collections.abc import Generator
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points, polylabel

from rip_opt.agent.action_log import ActionLog
from rip_opt.agent.carry_route import carry_to
from rip_opt.agent.estimates import estimated_disks
from rip_opt.agent.fix_mode import FixMode, MissionAborted
from rip_opt.agent.following import follow_plan
from rip_opt.agent.guided_approach import ROUTE_RESOLUTION, route_to_view
from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Command, Grasp, GripperResult, Observation, Release
from rip_opt.agent.outcome import Estimate, FailureKind, Outcome
from rip_opt.agent.placement import choose_release_spot
from rip_opt.agent.records import (
    ActionKind,
    ActionRecord,
    BrakeEvent,
    FixEvent,
    Latency,
    MissionStatus,
    Pause,
    PlanRecord,
    ReplanCondition,
    ReplanEvent,
    WordLetter,
)
from rip_opt.agent.routing import grid_route
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.belief import Belief, Camera
from rip_opt.belief.camera import Measurement
from rip_opt.errors import PlanningError, RipOptError, TaskInfeasible
from rip_opt.formulations.cbf_qp import FilterStatus
from rip_opt.formulations.info_refine import InfoRefineSolverCache
from rip_opt.informative import InformativePlan, InformativeTreePlanner
from rip_opt.informative.grasp import grasp_point
from rip_opt.informative.plan import PlanStatus
from rip_opt.params.mission import MissionParams, check_step_bound
from rip_opt.params.planner import TreePlannerParams
from rip_opt.reactive import ReactiveController
from rip_opt.reactive.convex import vector_norm
from rip_opt.reactive.gripping import gripped_disk, held_object_center
from rip_opt.reactive.map_staging import MapStaging
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.symbolic import SymbolicController
from rip_opt.symbolic.controller import Action
from rip_opt.world.fitting import release_room
from rip_opt.world.workspace import FreeSpace

__all__ = ["STOPPED_COMPUTE", "Act", "Agent", "AgentReport", "AgentState", "MissionAborted", "MissionTimeout"]

logger = logging.getLogger(__name__)

STOPPED_COMPUTE = "computing with the robot stopped"
"""What a :class:`Pause` that was not declared is for: a call after a request (the robot stands) that took
longer than ``dt / 2``.  Its count depends on the machine, unlike the declared pauses'."""

T = TypeVar("T")
Act = Generator[Command, Observation, T]
"""A behaviour of the agent: yields commands, receives observations, returns its value."""
#: Most control periods :attr:`Agent.travelled` keeps (at ``dt = 0.05`` s, the last 100 s of driving).
TRAVELLED_PERIODS = 2000
#: How far (m, rad) a retraced period may end from the pose it retraces before :meth:`Agent.retrace` stops.
RETRACE_TOLERANCE = 1e-6


#: Camera readings taken in place, at most, when the estimate leaves no free grasp point (:meth:`Agent.grasp`).
MAX_REREADS = 8


class MissionTimeout(RipOptError):
    """The mission's time limit (``mission.time_limit``) was reached."""


class _PlannerCannotStart(RipOptError):
    """Internal: the informative planner rejected every start it was asked with."""


class AgentState(str, enum.Enum):
    """Where an agent stands: ``READY`` (no observation yet), ``RUNNING`` or ``DONE``."""

    READY = "ready"
    RUNNING = "running"
    DONE = "done"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True, eq=False)
class AgentReport:
    """What only the robot can know of its mission (the agent's part of a
    :class:`~rip_opt.sim.result.MissionResult`): how it ended by its own account (``status``, ``reason``;
    ``RUNNING`` statuses are None), the action log, replanning and Fix events, the executed word, notes,
    the safety filter's brakes and counts, the failure causes met, the path length from the observed poses,
    the compute time of its control periods (``latency``) and its declared pauses, and the trace parts it
    recorded — the action index of every control period (``action_index``, the
    first entry for the start), belief snapshots, planned paths and the shapes of the sensed obstacles."""

    status: MissionStatus | None
    reason: str
    task: str
    actions: tuple[ActionRecord, ...]
    replans: tuple[ReplanEvent, ...]
    fixes: tuple[FixEvent, ...]
    word: tuple[WordLetter, ...]
    notes: tuple[str, ...]
    brakes: tuple[BrakeEvent, ...]
    causes: tuple[FailureKind, ...]
    filter_interventions: int
    filter_failures: int
    path_length: float
    action_index: np.ndarray
    belief_times: np.ndarray
    belief_means: np.ndarray
    belief_covariances: np.ndarray
    planned_paths: tuple[tuple[float, np.ndarray], ...]
    sensed_obstacles: tuple[tuple[str, np.ndarray], ...]
    latency: Latency
    pauses: tuple[Pause, ...]


class Agent:
    """The robot's autonomy for one mission (module docstring); owns all its mutable state.

    Parameters
    ----------
    knowledge : Knowledge
        What the robot is given (:meth:`Knowledge.from_scenario` builds it from a scenario).
    seed : int
        Seed of the agent's random choices (planner seeds, put-down spots) when ``rng`` is not given.
    rng : numpy.random.Generator, optional
        The generator to draw from instead (a simulation may share one stream with its world).
    params : MissionParams, optional
        Overrides ``knowledge.mission``.
    """

    def __init__(self, knowledge: Knowledge, seed: int = 0, rng: np.random.Generator | None = None,
                 params: MissionParams | None = None) -> None:
        self.knowledge = knowledge
        self.params = params or knowledge.mission
        robot = knowledge.robot
        check_step_bound(self.params, robot.radius, robot.v_max)
        self.rng = rng if rng is not None else np.random.default_rng(int(seed))
        self.robot = robot
        self.camera = Camera.for_robot(robot)
        self.belief: Belief = knowledge.prior_belief()
        self.names = knowledge.object_names
        self.radii = np.array([o.radius for o in knowledge.objects])
        self.pose = np.array(robot.start_pose, dtype=float)
        self.time = 0.0
        self.holding: int | None = None
        self.controller = ReactiveController.from_robot(knowledge.workspace, robot, knowledge.controller)
        self.map_staging = MapStaging(self.controller)
        self.memory = SensedMap(knowledge.workspace)
        self.refine_cache: InfoRefineSolverCache | None = None
        self.range_limit: dict[int, float] = {}
        # Waypoints are planned for the disk the reactive field steers (radius grown by its margin), so the
        # field can reach every waypoint the planner returns.
        self.plan_radius = knowledge.planning_radius
        self.log = ActionLog()
        self.fixes: list[FixEvent] = []
        self.notes: list[str] = []
        self.brakes: list[BrakeEvent] = []
        self.path_length = 0.0
        self.filter_interventions = 0
        self.filter_failures = 0
        self.fix = FixMode(self)
        self.symbolic: SymbolicController | None = None
        self.state = AgentState.READY
        self.status: MissionStatus | None = None
        self.reason = ""
        self._observation: Observation | None = None
        self._program: Act[None] | None = None
        self._action_index: list[int] = [self.log.current]
        self._belief_t: list[float] = []
        self._belief_mean: list[np.ndarray] = []
        self._belief_cov: list[np.ndarray] = []
        self.planned_paths: list[tuple[float, np.ndarray]] = []
        self.pauses: list[Pause] = []
        self._period_times: list[float] = []
        self._planned = 0.0
        self._moving = False  # whether the last command was a control period (the robot moves meanwhile)
        self._pausing: list[str] = []  # the work declared as a pause in this call
        # The periods driven since the held object was grasped, newest last: (pose before, v, ω); what
        # :meth:`retrace` drives back along.
        self.travelled: deque[tuple[np.ndarray, float, float]] = deque(maxlen=TRAVELLED_PERIODS)
        self._snapshot_belief()

    # ------------------------------------------------------------------ the control period
    def step(self, observation: Observation) -> Command | None:
        """Take in ``observation`` and return the next command, or None once the mission is over
        (:attr:`state` is then ``DONE`` and :attr:`status` says how it ended)."""
        if self.state is AgentState.DONE:
            return None
        self._take(observation)
        started = time.perf_counter()
        self._planned = 0.0
        moving, self._pausing = self._moving, []
        try:
            if self._program is None:
                self.state = AgentState.RUNNING
                self._program = self._mission()
                command: Command | None = next(self._program)
            else:
                command = self._program.send(observation)
        except StopIteration:
            self.state = AgentState.DONE
            command = None
        spent = time.perf_counter() - started
        self._moving = command is not None and command.moves
        if self._planned > 0.0 and "informative planning" not in self._pausing:
            self._pausing.append("informative planning")  # the robot stands still while the planner runs
        if self._pausing:
            self.pauses.append(Pause(self.time, spent, "; ".join(self._pausing)))
        elif moving:  # a control period: the robot moved on the last command while the agent computed
            self._period_times.append(spent)
        elif spent > 0.5 * self.params.dt:  # after a request the robot stands: long compute is a pause too
            self.pauses.append(Pause(self.time, spent, STOPPED_COMPUTE))
        return command

    def pause(self, what: str) -> Act[bool]:
        """Declare the work that follows, up to the next command, a pause for ``what``: a moving robot is
        stopped first (a pausing :class:`Command`; returns True, the observation is then a fresh one), a
        robot that stands (after a request) stays so (returns False).  The call is recorded as a
        :class:`Pause`, not as a control period (docs/concepts/agent-and-worlds.md#latency-and-pauses)."""
        stopped = False
        if self._moving:
            yield Command(pausing=True)
            stopped = True
        self._pausing.append(what)
        return stopped

    def stop(self, status: MissionStatus, reason: str) -> None:
        """End the mission from outside (e.g. the world reports a collision): no command follows."""
        if self._program is not None:
            self._program.close()
        self.state = AgentState.DONE
        self.status, self.reason = status, reason

    def _take(self, observation: Observation) -> None:
        previous = self._observation
        self._observation = observation
        pose = observation.pose
        if previous is not None and observation.time > previous.time:
            self.path_length += math.hypot(float(pose[0] - self.pose[0]), float(pose[1] - self.pose[1]))
        self.pose = pose
        self.time = float(observation.time)
        holding = None if observation.holding is None else self.names.index(observation.holding)
        if holding != self.holding:
            self.travelled.clear()
        self.holding = holding

    def report(self) -> AgentReport:
        """The agent's part of the mission's result (:class:`AgentReport`)."""
        return AgentReport(
            status=self.status, reason=self.reason, task=self.knowledge.task, actions=self.log.records(),
            replans=tuple(self.log.replans), fixes=tuple(self.fixes), word=tuple(self.log.word),
            notes=tuple(self.notes), brakes=tuple(self.brakes), causes=tuple(self.log.causes),
            filter_interventions=self.filter_interventions, filter_failures=self.filter_failures,
            path_length=self.path_length, action_index=np.array(self._action_index, dtype=int),
            latency=Latency.of(self._period_times, 0.5 * self.params.dt), pauses=tuple(self.pauses),
            belief_times=np.array(self._belief_t), belief_means=np.array(self._belief_mean),
            belief_covariances=np.array(self._belief_cov), planned_paths=tuple(self.planned_paths),
            sensed_obstacles=self.memory.shapes())

    def _snapshot_belief(self) -> None:
        self._belief_t.append(self.time)
        self._belief_mean.append(np.array(self.belief.mean))
        self._belief_cov.append(np.array(self.belief.covariance))

    @property
    def replans(self) -> list[ReplanEvent]:
        return self.log.replans

    # ------------------------------------------------------------------ sensing and motion
    def sense(self) -> SensedWorld:
        """Take in the last observation's range scan (the sensed map grows) and return what the reactive
        controller may use now."""
        observation = self._observation
        assert observation is not None
        if observation.scan is None:
            raise RipOptError("the last observation has no range scan (the agent said it would not need it)")
        return self.memory.observe(observation)

    def apply(self, v: float, omega: float, scan: bool = True) -> Act[None]:
        """One control period of ``(v, ω)``; the time limit is checked after it.  ``scan`` False: this
        period's range scan will not be used (the world may leave it out)."""
        self._action_index.append(self.log.current)
        before = self.pose.copy()
        yield Command(v, omega, self.params.dt, scan=scan)
        if self.holding is not None and (v != 0.0 or omega != 0.0):
            self.travelled.append((before, float(v), float(omega)))
        if self.time > self.params.time_limit:
            raise MissionTimeout(f"the simulated-time limit of {self.params.time_limit:.0f} s was reached")

    def retrace(self, distance: float) -> Act[float]:
        """Drive back along the periods driven since the grasp (:attr:`travelled`), each one reversed
        (``(−v, −ω)`` for the same period: the unicycle's exact arc retraced), until the robot's centre has
        come back ``distance`` m or the record ends; returns the distance come back.  Every pose on the way
        is one the robot and the held object have already occupied without collision.  Stops early when the
        world does not put the robot where it stood before."""
        back = 0.0
        while back < distance and self.travelled:
            before, v, omega = self.travelled.pop()
            yield from self.apply(-v, -omega)
            self.travelled.pop()  # the reversed period itself
            turn = math.remainder(float(self.pose[2] - before[2]), 2.0 * math.pi)
            if float(np.abs(self.pose[:2] - before[:2]).max()) > RETRACE_TOLERANCE or abs(turn) > RETRACE_TOLERANCE:
                self.travelled.clear()
                break
            back += abs(v) * self.params.dt
        return back

    def _refresh(self) -> Act[None]:
        """A fresh observation (with its scan) without moving, after periods that did without the scan."""
        if self._observation is not None and self._observation.scan is None:
            yield Command()

    def _request(self, command: Command) -> Act[Observation]:
        """An instantaneous request (gripper or camera); returns the world's answer.  A grasp request is a
        sample of the trace (the world records the state after it), so the action index is kept for it too."""
        if isinstance(command.gripper, Grasp):
            self._action_index.append(self.log.current)
        observation = yield command
        return observation

    def controlled_point(self) -> np.ndarray:
        if self.holding is None:
            return self.pose[:2].copy()
        return gripped_disk(self.pose, self.robot.radius, float(self.radii[self.holding]))[0]

    def staged_field_map(self, sensed: SensedWorld, holding: float | None,
                         point: np.ndarray) -> tuple[BaseGeometry, ...]:
        """The polygons the field is built on this period: the map catches up with ``sensed`` by at most
        ``map_work_budget`` units per period while the robot moves (:mod:`rip_opt.reactive.map_staging`);
        work left over is noted once, when it is spread."""
        spread = self.map_staging.spread_updates
        field_map = self.map_staging.polygons(sensed, holding, self.params.map_work_budget, point)
        if self.map_staging.spread_updates != spread:
            self.notes.append(f"t={self.time:.1f} s: {self.map_staging.outstanding} polygons of map work "
                              f"spread over the next periods, the robot moving on")
        return field_map

    def drive(self, targets: np.ndarray, tolerance: float | None = None, stall_time: float | None = None,
              max_time: float | None = None, law: str = "field") -> Act[Outcome]:
        """Follow ``targets`` (one point or a list) with the reactive controller until arrived or stuck."""
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        tol = self.knowledge.controller.arrive_tolerance if tolerance is None else tolerance
        stall_time = self.params.stall_time if stall_time is None else stall_time
        max_time = self.params.max_drive_time if max_time is None else max_time
        holding = None if self.holding is None else float(self.radii[self.holding])
        start = self.time
        best = math.inf
        best_time = self.time
        goal = targets[-1]
        # Progress is the length still to go along the targets: ‖p − t_j‖ + Σ_{k ≥ j} ‖t_{k+1} − t_k‖ for
        # the target j the controller tracks now (a route may first lead away from its goal).
        legs = np.r_[np.cumsum(np.linalg.norm(np.diff(targets, axis=0), axis=1)[::-1])[::-1], 0.0]
        index = 0
        while True:
            point = self.controlled_point()
            dist = vector_norm(point - goal)  # np.linalg.norm's float, without its argument handling
            if dist <= tol:
                return Outcome.success()
            to_go = vector_norm(point - targets[index]) + float(legs[index])
            if to_go < best - 0.05:
                best, best_time = to_go, self.time
            if self.time - best_time > stall_time:
                return Outcome.failure(FailureKind.STALLED,
                                       f"no progress toward ({goal[0]:.2f}, {goal[1]:.2f}) for {stall_time:.0f} s "
                                       f"(stopped {dist:.2f} m away)")
            if self.time - start > max_time:
                return Outcome.failure(FailureKind.DRIVE_TIME_LIMIT,
                                       f"did not reach ({goal[0]:.2f}, {goal[1]:.2f}) within {max_time:.0f} s")
            sensed = self.sense()
            field_map = self.staged_field_map(sensed, holding, point) if law == "field" else None
            step = self.controller.step(self.pose, sensed, targets, holding, law=law, field_map=field_map)
            index = step.waypoint_index
            if step.filter_active:
                self.filter_interventions += 1
            if step.braked:
                self.filter_failures += 1
                self.brakes.append(BrakeEvent(self.time, (float(self.pose[0]), float(self.pose[1])),
                                              FilterStatus(step.filter_status)))
            if step.arrived:
                return Outcome.success()
            yield from self.apply(float(step.command[0]), float(step.command[1]))

    def drive_routed(self, goal: np.ndarray, accept_within: float = 0.0) -> Act[Outcome]:
        """:meth:`drive` to ``goal``; a stall within ``accept_within`` of it counts as arrived; a stall
        farther away follows a global grid route through the known and sensed map (other objects at
        their estimated disks) and tries again (:mod:`rip_opt.agent.routing`)."""
        first = yield from self.drive(goal)
        if first.ok:
            return first
        if np.linalg.norm(self.controlled_point() - np.asarray(goal, dtype=float)) <= accept_within:
            return Outcome.success()
        yield from self.pause("route around the obstacles")
        cp = self.knowledge.controller
        # The route must leave the room the safety filter keeps (its margin), plus a little slack.
        if self.holding is None:
            body = self.robot.radius + max(cp.margin, cp.lookahead) + self.params.route_slack
        else:
            body = self.robot.radius + float(self.radii[self.holding]) + cp.margin + self.params.route_slack
        others = estimated_disks(self.names, self.belief, self.radii, exclude=(self.holding,))
        free = self.knowledge.workspace.free_space(body, [*self.memory.planning_obstacles(), *others])
        route = grid_route(free, self.controlled_point(), np.asarray(goal, dtype=float))
        if route is None:  # a door only a little wider than the disk needs a finer grid
            route = grid_route(free, self.controlled_point(), np.asarray(goal, dtype=float),
                               resolution=ROUTE_RESOLUTION)
        if route is None and self.holding is not None:  # the circumscribed disk does not fit: plan the footprint
            return (yield from self._carry_footprint(goal, first))
        if route is None:
            return Outcome.failure(FailureKind.NO_ROUTE, f"{first.reason}; no route around the obstacles known so far")
        self.notes.append(f"t={self.time:.1f} s: drive stalled ({first.reason}); "
                          f"following a {len(route)}-waypoint route")
        # Along a route that is free in the map, a go-to-point input filtered by the CBF-QP is enough;
        # the filter keeps the robot safe where the field's separation assumptions break.
        second = yield from self.drive(route, law="direct")
        if second.ok:
            return second
        assert second.cause is not None
        if self.holding is not None:
            return (yield from self._carry_footprint(goal, second))
        return Outcome.failure(second.cause, f"{first.reason}; the detour failed too: {second.reason}")

    def _carry_footprint(self, goal: np.ndarray, failed: Outcome) -> Act[Outcome]:
        """Fallback while carrying: a footprint route with its heading (:mod:`rip_opt.agent.carry_route`)."""
        yield from self.pause("footprint route")
        outcome = yield from carry_to(self, np.asarray(goal, dtype=float), self.knowledge.controller.arrive_tolerance)
        if outcome.ok:
            return outcome
        assert outcome.cause is not None
        return Outcome.failure(outcome.cause, f"{failed.reason}; {outcome.reason}")

    def turn_towards(self, point: np.ndarray, tolerance: float = 0.05, max_time: float = 20.0) -> Act[None]:
        """Rotate in place until the heading points at ``point``."""
        start = self.time
        while self.time - start < max_time:
            delta = np.asarray(point, dtype=float) - self.pose[:2]
            err = math.atan2(delta[1], delta[0]) - self.pose[2]
            err = math.atan2(math.sin(err), math.cos(err))
            if abs(err) < tolerance:
                break
            omega = float(np.clip(2.0 * err, -self.robot.omega_max, self.robot.omega_max))
            yield from self.apply(0.0, omega, scan=False)
        yield from self._refresh()

    # ------------------------------------------------------------------ planning
    def correlated_with(self, obj: int) -> list[int]:
        """``obj`` and the objects whose prior is correlated with it in the online belief (a nonzero
        cross-covariance block): those whose readings the planner counts on to localise ``obj``."""
        cov = self.belief.covariance
        rows = slice(2 * obj, 2 * obj + 2)
        return [obj] + [j for j in range(len(self.names))
                        if j != obj and np.any(cov[rows, 2 * j:2 * j + 2] != 0.0)]

    def _range_limit(self, obj: int) -> tuple[float, int] | None:
        """The shortest range limit (condition (i)) among ``obj`` and the objects correlated with it, and whose."""
        limits = [(self.range_limit[j], j) for j in self.correlated_with(obj) if j in self.range_limit]
        return min(limits) if limits else None

    def planning_camera(self, obj: int) -> Camera:
        """The camera the planner assumes for ``obj``: the real one, with its range shortened below every
        distance (to the estimate) from which ``obj``, or an object correlated with it whose reading the plan
        counted on, was expected but not seen (condition (i)).  One range serves every object of the plan,
        so a limit learnt on a correlated object shortens it for the target too: conservative, and the
        plan no longer expects the reading that did not come."""
        found = self._range_limit(obj)
        if found is None or found[0] >= self.camera.sensing_range:
            return self.camera
        return Camera(max(found[0], 1e-3), self.camera.sigma0, self.camera.kappa)

    def _blocker_of_the_way(self, obj: int, failed: InformativePlan) -> tuple[int | None, InformativePlan | None]:
        """Whether a movable object is what stops the plan for ``obj``: the planner is asked again with the
        objects ignored (same seed, no draw from the agent's generator); when that plan succeeds, the first
        other object whose estimated disk its path crosses (grown by the planning disk) is the blocker.
        Returns the blocker (or None) and the plan without objects (or None when not asked)."""
        base = self.knowledge.planner
        if not base.objects_as_obstacles or len(self.names) < 2 or self.holding is not None:
            return None, None
        relaxed = dataclasses.replace(base, objects_as_obstacles=False)
        try:
            plan = self._planner(obj, relaxed).plan(self.pose, self.belief, obj, seed=failed.seed)
        except PlanningError:
            return None, None
        if not plan.succeeded:
            return None, plan
        points = [np.asarray(w, dtype=float) for w in plan.waypoints]
        if plan.grasp_point is not None:
            points.append(np.asarray(plan.grasp_point, dtype=float))
        path = LineString(points) if len(points) > 1 else Point(*points[0])
        crossed = []
        for j in range(len(self.names)):
            if j == obj:
                continue
            disk = Point(*self.belief.mean[j]).buffer(float(self.radii[j]) + self.plan_radius)
            if path.intersects(disk):
                crossed.append((path.project(Point(*self.belief.mean[j])) if len(points) > 1 else 0.0, j))
        return (min(crossed)[1] if crossed else None), plan

    def _assumptions(self, obj: int, relaxed: InformativePlan | None = None) -> str:
        """What a planner's verdict on ``obj`` rests on beyond the map: the grown disk, a shortened range, the
        other objects where they are believed to be (unless a plan that ignores them fails as well)."""
        notes = []
        others = [self.names[j] for j in range(len(self.names)) if j != obj]
        if self.knowledge.planner.objects_as_obstacles and others:
            if relaxed is not None and not relaxed.succeeded:
                notes.append("whatever the arrangement of the other objects (a plan that ignores them fails too)")
            else:
                notes.append(f"with {', '.join(others)} where the robot believes them to be (the planner keeps "
                             "off their disks; moving them may open a way)")
        if self.plan_radius > self.robot.radius:
            notes.append(f"for the planning disk of radius {self.plan_radius:g} m = robot radius "
                         f"{self.robot.radius:g} + controller field_margin "
                         f"{self.knowledge.controller.field_margin:g} (a smaller field_margin opens narrower gaps)")
        camera = self.planning_camera(obj)
        found = self._range_limit(obj)
        if camera.sensing_range < self.camera.sensing_range and found is not None:
            notes.append(f"with the sensing range assumed {camera.sensing_range:.2f} m instead of "
                         f"{self.camera.sensing_range:g} m, because {self.names[found[1]]} was not seen from closer "
                         "than that to its estimate: the prior may be wrong (widen prior_cov or lengthen "
                         "sensing_range)")
        estimate = Point(*self.belief.mean[obj])
        near = [o.name for o in self.memory.planning_obstacles()
                if o.geometry.distance(estimate) <= self.camera.sensing_range]
        if near:
            notes.append(f"with the obstacles sensed on the way within sensing range of its estimate "
                         f"({', '.join(near)}), which may block sight of it or access to it")
        return "; " + "; ".join(notes) if notes else ""

    def _planner(self, obj: int, params: TreePlannerParams | None = None,
                 radius: float | None = None) -> InformativeTreePlanner:
        return InformativeTreePlanner(
            self.knowledge.workspace, self.planning_camera(obj),
            params if params is not None else self.knowledge.planner,
            robot_radius=self.plan_radius if radius is None else radius,
            object_radii={o.name: o.radius for o in self.knowledge.objects},
            sensed_obstacles=self.memory.planning_obstacles())

    def plan_for(self, obj: int) -> InformativePlan:
        """Tree (then refinement) plan for object ``obj`` from the current pose and online belief.

        The planner is asked with the field's disk and the objects as obstacles; when the robot stands
        where that start is not free (an estimate moved onto it, or it was pushed close to an obstacle),
        it is asked again without the objects, then with the robot's true radius.  Raises
        ``_PlannerCannotStart`` when every start is rejected.
        """
        seed = int(self.rng.integers(2**31 - 1))
        base = self.knowledge.planner
        relaxed = dataclasses.replace(base, objects_as_obstacles=False)
        attempts = ((base, self.plan_radius), (relaxed, self.plan_radius), (relaxed, self.robot.radius))
        error = ""
        for params, radius in attempts:
            planner = self._planner(obj, params, radius)
            try:
                plan = planner.plan(self.pose, self.belief, obj, seed=seed)
            except PlanningError as exc:
                error = str(exc)
                continue
            break
        else:
            raise _PlannerCannotStart(f"the informative planner cannot start here: {error}")
        tree_cost, tree_time = plan.cost, plan.time
        self._planned += tree_time
        refine_status, refine_time = "disabled", 0.0
        if plan.succeeded and self.knowledge.refine.enabled and plan.waypoints.shape[0] > 2:
            plan, refine_status, refine_time = self._refine(planner, plan)
        self.log.plans.append(PlanRecord(
            time=self.time, object=self.names[obj], status=PlanStatus(plan.status), source=plan.source,
            n_waypoints=int(plan.waypoints.shape[0]), tree_cost=float(tree_cost), final_cost=float(plan.cost),
            tree_time=float(tree_time), refine_status=refine_status, refine_time=refine_time,
            iterations=plan.iterations, nodes=plan.nodes))
        self.planned_paths.append((self.time, np.array(plan.waypoints)))
        return plan

    def _refine(self, planner: InformativeTreePlanner, plan: InformativePlan) -> tuple[InformativePlan, str, float]:
        """The planner's own refinement of its plan (its map, camera, radii and obstacle setting); the
        status is IPOPT's, or the refinement's outcome when IPOPT did not run."""
        t0 = time.perf_counter()
        try:
            if self.refine_cache is None:
                self.refine_cache = InfoRefineSolverCache()
            refined = planner.refine(plan, self.belief, params=self.knowledge.refine, cache=self.refine_cache)
        except RipOptError as exc:
            self.notes.append(f"refinement failed ({exc}); the tree plan was used")
            return plan, "error", time.perf_counter() - t0
        record = refined.refinement
        if record is None:
            status = refined.source
        else:
            status = record.ipopt_status.value if record.ipopt_status is not None else record.outcome.value
        return refined, status, time.perf_counter() - t0

    # ------------------------------------------------------------------ actions
    def measure(self) -> Act[set[int]]:
        """Camera readings from the current pose fused into the online belief; returns who was seen."""
        observation = yield from self._request(Command(read_camera=True))
        pose = (float(observation.pose[0]), float(observation.pose[1]), float(observation.pose[2]))
        readings = []
        for reading in observation.camera:
            if reading.name not in self.names:
                logger.warning("camera reading of an unknown object %r ignored", reading.name)
                continue
            k = self.names.index(reading.name)
            if k == self.holding:
                continue
            s2 = float(self.camera.noise_variance(float(np.hypot(*reading.position))))
            readings.append(Measurement(k, reading.position, pose, ((s2, 0.0), (0.0, s2))))
        self.belief = self.belief.update(readings, self.camera)
        self._snapshot_belief()
        return {m.object_index for m in readings}

    def grasp(self, obj: int) -> Act[Outcome]:
        """``GraspObject(i)``: localise (informative waypoints, replanning) then grasp."""
        if self.holding is not None:
            return Outcome.failure(FailureKind.ALREADY_HOLDING, f"the gripper already holds {self.names[self.holding]}")
        name = self.names[obj]
        eps = self.knowledge.planner.epsilon
        replans = 0
        guided = False
        cleared = 0
        rereads = 0
        while True:
            yield from self._look_where_scanned(obj)
            if self.belief.marginal_det(obj) <= eps:
                break
            yield from self.pause("informative planning")
            try:
                plan = self.plan_for(obj)
            except _PlannerCannotStart as exc:
                return Outcome.failure(FailureKind.PLANNER_CANNOT_START, str(exc))
            if plan.status == PlanStatus.NO_GRASP_POINT and rereads < MAX_REREADS:
                # The estimate sits where no grasp point is free (a wrong prior pulls the posterior of a far
                # reading into a wall): while the camera sees the object from here, more readings pull the
                # estimate to where it is (the prior's weight is fixed, the readings' grows), then plan again.
                rereads += 1
                if obj in (yield from self.measure()):
                    continue
                rereads = MAX_REREADS  # not in view from here: more readings in place cannot help
            if not plan.succeeded and plan.status != PlanStatus.NO_GRASP_POINT and not guided:
                guided = True  # once per grasp: a map route to where the object is in view, then a new tree
                if (yield from route_to_view(self, obj)).ok:
                    continue
            if not plan.succeeded:
                blocker, relaxed = self._blocker_of_the_way(obj, plan)
                if blocker is not None and cleared < len(self.names) - 1:
                    cleared += 1
                    why = f"{self.names[blocker]} blocks the only informative way to {name}"
                    outcome = yield from self.fix.clear_way(obj, blocker, why)
                    if outcome.ok:
                        continue
                    assert outcome.cause is not None
                    return Outcome.failure(outcome.cause, f"no informative path for {name} with "
                                                          f"{self.names[blocker]} where it is, and clearing the way "
                                                          f"failed: {outcome.reason}")
                cause = (FailureKind.NO_GRASP_POINT if plan.status == PlanStatus.NO_GRASP_POINT
                         else FailureKind.NO_INFORMATIVE_PATH)
                status = PlanStatus(plan.status)
                return Outcome.failure(cause, f"no informative path for {name}: {status.explanation} "
                                              f"({status.value}: {plan.stop_reason}){self._assumptions(obj, relaxed)}")
            followed = yield from follow_plan(self, plan, obj)
            if followed.condition is None and self.belief.marginal_det(obj) <= eps:
                break
            condition, detail = followed.condition, followed.detail
            if condition is None:
                condition = ReplanCondition.UNCERTAINTY
                detail = f"det Σ = {self.belief.marginal_det(obj):.2e} > ε after the plan"
            event = ReplanEvent(self.time, name, condition, followed.index, (float(self.pose[0]), float(self.pose[1])),
                                detail)
            self.log.replans.append(event)
            replans += 1
            if self.belief.marginal_det(obj) <= eps:
                break  # localised on the way: go and grasp it (the replanning event stays in the log)
            if replans > self.params.max_replans:
                return Outcome.failure(FailureKind.NOT_LOCALISED,
                                       f"{name} was not localised after {replans - 1} replans; "
                                       f"last: ({condition.value}) {detail}")
        return (yield from self._approach_and_grasp(obj))

    def clear_the_way(self, obj: int, goal: np.ndarray, reason: str) -> Act[Outcome | None]:
        """Move aside the movable object that stops the drive to ``goal`` on the way to grasp ``obj``
        (:meth:`FixMode.route_blocker`, :meth:`FixMode.clear_way`); None when no object is to blame."""
        blocker = self.fix.route_blocker(obj, goal, within=self.params.blocker_distance)
        if blocker is None:
            return None
        return (yield from self.fix.clear_way(obj, blocker, f"{self.names[blocker]} stops the way to "
                                                            f"{self.names[obj]} ({reason})"))

    def _look_where_scanned(self, obj: int) -> Act[None]:
        """Before each plan to localise ``obj``: if a range scan recognised it outside the 3-σ ellipse of the
        belief (Mahalanobis distance > 3 of the seen centre), turn there and read the camera.  The scan
        names an object wherever it lies, the camera's belief may not expect it there (a wrong prior); a
        reading fuses it in the usual way (no range reading enters the belief) and clears the range limit
        learnt where the object was expected and not seen.  Nothing is done when no scan saw it, or it was
        seen where the belief expects it."""
        seen = self.memory.last_seen_object(self.names[obj])
        if seen is None:
            return
        centre = np.asarray(seen.center, dtype=float)
        delta = centre - self.belief.marginal_mean(obj)
        cov = self.belief.marginal_cov(obj)
        if float(delta @ np.linalg.solve(cov, delta)) <= 9.0:
            return
        self.notes.append(f"t={self.time:.1f} s: the scan saw {self.names[obj]} at ({centre[0]:.2f}, {centre[1]:.2f}), "
                          f"outside its estimate's 3-σ ellipse: looking there with the camera")
        yield from self.turn_towards(centre)
        seen_now = yield from self.measure()
        if obj not in seen_now:  # out of the camera's view from here: come within half its range, look again
            away = self.pose[:2] - centre
            distance = float(np.linalg.norm(away))
            near = 0.5 * self.camera.sensing_range
            if distance > near:
                yield from self.drive_routed(centre + away * (near / distance), accept_within=0.25 * near)
                yield from self.turn_towards(centre)
                seen_now = yield from self.measure()
        if obj in seen_now:
            self.range_limit.pop(obj, None)

    def grasp_free_space(self) -> FreeSpace:
        """Free space of the robot disk in the known and sensed map (grasp points, Fix spots)."""
        return self.knowledge.workspace.free_space(self.robot.radius, self.memory.planning_obstacles())

    def _turn_free_space(self, obj: int) -> FreeSpace:
        """Stances from which the robot can turn with ``obj`` in the gripper: the disk ``B(x, r + 2ρ + m)``
        (everything the held object sweeps in a full turn, with the filter's margin ``m``) clear of the known
        and sensed map and of the other objects' estimated disks.  A grasp point there makes the grasp and
        the first turn after it collision-free."""
        others = estimated_disks(self.names, self.belief, self.radii, exclude=(obj, self.holding))
        body = self.robot.radius + 2.0 * float(self.radii[obj]) + self.knowledge.controller.margin
        return self.knowledge.workspace.free_space(body, [*self.memory.planning_obstacles(), *others])

    def _grasp_stance(self, obj: int, mean: np.ndarray, contact: float) -> np.ndarray | None:
        """The grasp point on the circle ``contact`` around ``mean``: where the robot can turn with ``obj``
        (:meth:`_turn_free_space`), else where its disk alone is free; None when neither has one."""
        target = grasp_point(mean, contact, self.pose[:2], self._turn_free_space(obj))
        if target is None:  # no stance with room to turn: the robot's disk alone
            target = grasp_point(mean, contact, self.pose[:2], self.grasp_free_space())
        return target

    def _on_the_floor(self, obj: int, mean: np.ndarray) -> np.ndarray | None:
        """The point nearest to ``mean`` where the disk of ``obj`` is clear of the known map (the object cannot
        be inside a wall or a piece of furniture), or None when ``mean`` is such a point already."""
        free = self.knowledge.workspace.free_space(float(self.radii[obj]))
        if free.is_empty or bool(free.contains(mean)[0]):
            return None
        spot = nearest_points(free.region, Point(float(mean[0]), float(mean[1])))[0]
        return np.array([spot.x, spot.y], dtype=float)

    def _approach_and_grasp(self, obj: int) -> Act[Outcome]:
        """Drive to ``x*`` around the estimate, face it, read the camera at close range and re-aim.

        The grasp point is taken where the robot can turn with the object (:meth:`_turn_free_space`), else
        where its disk is free.  The close-range reading (σ = σ0 + κ(r + ρ)) refines the estimate; when it
        moves the mean by more than ``reaim_distance`` the grasp point is recomputed and approached again (at
        most ``max_reaims`` times).  A movable object that stops the approach is moved aside once (Fix mode,
        :meth:`FixMode.clear_way`).  Then, when ``det Σ_i ≤ ε``, the gripper closes; the world says whether it
        closed on the object (the arm reaches ``grasp_tolerance`` around its contact point).
        """
        name = self.names[obj]
        contact = self.robot.radius + float(self.radii[obj])
        cleared = False
        aims = 0
        while aims <= self.params.max_reaims:  # the approach and its re-aims (clearing the way is not one)
            mean = self.belief.marginal_mean(obj)
            yield from self.pause("grasp stance")  # planning, with the robot stopped
            target = self._grasp_stance(obj, mean, contact)
            fitted = self._on_the_floor(obj, mean) if target is None else None
            if fitted is not None:  # a noisy reading put the estimate into a wall: aim where the object fits
                self.notes.append(f"t={self.time:.1f} s: the estimate of {name} ({mean[0]:.2f}, {mean[1]:.2f}) "
                                  f"overlaps the known map; aiming at ({fitted[0]:.2f}, {fitted[1]:.2f})")
                mean = fitted
                target = self._grasp_stance(obj, mean, contact)
            if target is None:
                return Outcome.failure(FailureKind.NO_GRASP_POINT,
                                       f"no collision-free grasp point around the estimate of {name}")
            reached = yield from self.drive_routed(target, accept_within=self.params.grasp_tolerance)
            if not reached.ok and np.linalg.norm(self.pose[:2] - target) > contact + self.params.grasp_tolerance:
                blocker = self.fix.route_blocker(obj, target, within=self.params.blocker_distance)
                if blocker is not None and not cleared:  # a movable object in the way: move it aside, once
                    cleared = True
                    why = f"{self.names[blocker]} stops the approach to {name} ({reached.reason})"
                    moved = yield from self.fix.clear_way(obj, blocker, why)
                    if moved.ok:
                        continue
                    assert moved.cause is not None
                    return Outcome.failure(moved.cause, f"could not reach the grasp point of {name}: "
                                                        f"{reached.reason}; clearing the way failed: {moved.reason}")
                return Outcome.failure(FailureKind.GRASP_POINT_UNREACHABLE,
                                       f"could not reach the grasp point of {name}: {reached.reason}")
            yield from self.turn_towards(mean)
            yield from self.measure()
            if np.linalg.norm(self.belief.marginal_mean(obj) - mean) <= self.params.reaim_distance:
                break
            aims += 1
        mean = self.belief.marginal_mean(obj)
        yield from self.turn_towards(mean)
        det = self.belief.marginal_det(obj)
        estimate = Estimate.of(mean, self.belief.marginal_cov(obj))
        if det > self.knowledge.planner.epsilon:
            return Outcome.failure(FailureKind.NOT_LOCALISED, f"{name} is not localised (det Σ = {det:.2e} > ε)",
                                   det, estimate)
        answer = yield from self._request(Command(gripper=Grasp(name)))
        if answer.gripper is not GripperResult.GRASPED or answer.holding != name:
            return Outcome.failure(FailureKind.OUT_OF_REACH,
                                   f"{name} was not found at its estimate ({mean[0]:.2f}, {mean[1]:.2f}): the "
                                   f"gripper closed on nothing at the grasp point (det Σ = {det:.2e})", det, estimate)
        gripper = held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
        self.belief = self.belief.with_known_position(obj, gripper, self.params.released_floor)
        self.memory.forget_object(name)
        self._snapshot_belief()
        return Outcome.success(det, estimate)

    def put_down(self) -> Act[None]:
        """Open the gripper (the object's position becomes known) and back off ``backoff_distance``."""
        obj = self.holding
        assert obj is not None
        position = held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
        answer = yield from self._request(Command(gripper=Release()))
        if answer.holding is not None:
            raise MissionAborted(f"the gripper did not open on {self.names[obj]} ({answer.gripper})")
        self.belief = self.belief.with_known_position(obj, position, self.params.released_floor)
        self._snapshot_belief()
        # Back off so the released object is not in contact with the robot, as far as the robot's disk does
        # not get closer to the known and sensed map than it stands (a release beside a wall).
        v = -0.5 * self.robot.v_max
        free = self.grasp_free_space()
        for _ in range(int(self.params.backoff_distance / (0.5 * self.robot.v_max * self.params.dt)) + 1):
            step = v * self.params.dt * np.array([math.cos(self.pose[2]), math.sin(self.pose[2])])
            here, there = free.clearance(np.array([self.pose[:2], self.pose[:2] + step]))
            if there < min(0.0, float(here)):
                break
            yield from self.apply(v, 0.0, scan=False)
        yield from self._refresh()

    def known_position(self, obj: int) -> np.ndarray:
        """Where the robot knows object ``obj`` is: in the gripper's contact point while held, else the
        estimate (exact for an object the robot put down)."""
        if obj == self.holding:
            return held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
        return np.array(self.belief.mean[obj])

    def release(self, obj: int, region: str) -> Act[Outcome]:
        """``ReleaseObject(i, ℓ)``: carry the combined disk to the region, Fix mode if blocked.

        The goal is the region's centroid when the combined disk fits there in the known and sensed map,
        else a free spot of the region for the object's centre (:func:`~rip_opt.agent.placement.choose_release_spot`);
        a drive that fails is retried once at a new spot when the map has changed meanwhile.  A drive
        that fails with the object's centre already in ℓ and its disk free releases there.  On arrival
        the robot turns in place when that brings the object's centre into ℓ (:meth:`settle_in_region`).
        """
        if self.holding != obj:
            return Outcome.failure(FailureKind.NOT_HELD, f"{self.names[obj]} is not held")
        name = self.names[obj]
        yield from self.pause("release spot")
        goal = self._release_goal(obj, region)
        if goal is None:
            return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                   f"no free spot in {region} fits {name} (known and sensed obstacles, "
                                   f"other objects' estimates)")
        fixes = 0
        respots = 0
        while True:
            if self.fix.released_at is not None:
                goal, self.fix.released_at = self.fix.released_at, None
                outcome = yield from self.drive_routed(goal)
                if not outcome.ok and not (yield from self.settle_in_region(obj, region)):
                    refused = f"; moving the blocker was refused: {self.fix.refused}" if self.fix.refused else ""
                    return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                           f"release of {name} in {region} at another spot failed: "
                                           f"{outcome.reason}{refused}")
                break
            blocker = self.fix.blocker_at(obj, goal)
            if blocker is None:
                outcome = yield from self.drive_routed(goal)
                if outcome.ok or (yield from self.settle_in_region(obj, region)):
                    break
                blocker = self.fix.route_blocker(obj, goal, within=self.params.blocker_distance)
                if blocker is None:
                    again = None
                    if respots < 1:
                        yield from self.pause("release spot")
                        again = self._release_goal(obj, region, prefer_centroid=False)
                    if again is not None and np.linalg.norm(again - goal) > 0.05:
                        respots += 1
                        self.notes.append(f"t={self.time:.1f} s: release of {name} in {region} blocked "
                                          f"({outcome.reason}); trying another spot of {region}")
                        goal = again
                        continue
                    if respots < 1 and again is None:  # what the drive met leaves no spot of the region
                        return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                               f"no free spot in {region} fits {name} with what was sensed on the "
                                               f"way (the drive stopped: {outcome.reason})")
                    return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                           f"release of {name} in {region} failed: {outcome.reason}")
                reason = f"{self.names[blocker]} stops the progress ({outcome.reason})"
            else:
                reason = f"{self.names[blocker]} occupies the release spot in {region}"
            fixes += 1
            if fixes > self.params.max_fixes:
                return Outcome.failure(FailureKind.FIX_EXHAUSTED,
                                       f"Fix mode could not clear the way for {name} to {region}")
            fixed = yield from self.fix.run(obj, blocker, goal, reason, region)
            if not fixed.ok:
                assert fixed.cause is not None
                return Outcome.failure(fixed.cause, f"Fix mode failed: {fixed.reason}")
        # The release is the letter {release(i, ℓ)} only if the object's centre really ends in ℓ.
        settled = (yield from self.settle_in_region(obj, region)) or (yield from self._place_from_stance(obj, region))
        if not settled:
            centre = held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
            return Outcome.failure(FailureKind.NOT_IN_REGION,
                                   f"{name} would be released at ({centre[0]:.2f}, {centre[1]:.2f}), "
                                   f"outside {region}")
        yield from self.put_down()
        return Outcome.success()

    def _place_from_stance(self, obj: int, region: str) -> Act[bool]:
        """Put the held object's centre on a usable spot of ``region`` (:func:`rip_opt.world.fitting.release_room`,
        with what was sensed and the other objects' estimates) from a stance on its circle ``r + ρ``: drive the
        combined disk's centre to ``x* + ρ e`` (``e`` from the stance ``x*`` to the spot), face the spot, check.
        The fallback of a region narrower than the robot's reach, where driving to a spot and turning in place
        leaves the object's centre outside."""
        rho = float(self.radii[obj])
        reach = self.robot.radius + rho
        others = estimated_disks(self.names, self.belief, self.radii, exclude=(obj,))
        yield from self.pause("release spot")
        geometry = self.knowledge.workspace.region(region).geometry
        room = release_room(self.knowledge.workspace, geometry, self.robot.radius, rho,
                            [*self.memory.planning_obstacles(), *others])
        inner = room.buffer(-0.01) if not room.is_empty else room
        room = inner if not inner.is_empty else room
        if room.is_empty:
            return False
        part = max(getattr(room, "geoms", [room]), key=lambda g: g.area)  # the spot deepest inside the room
        spot = np.asarray(polylabel(part, tolerance=0.005).coords[0], dtype=float)
        stance = grasp_point(spot, reach, self.pose[:2], self.grasp_free_space())
        if stance is None:
            return False
        e = (spot - stance) / max(float(np.linalg.norm(spot - stance)), 1e-12)
        self.notes.append(f"t={self.time:.1f} s: placing {self.names[obj]} in {region} from a stance at "
                          f"({stance[0]:.2f}, {stance[1]:.2f})")
        target = stance + rho * e
        yield from self.drive_routed(target, accept_within=self.knowledge.controller.arrive_tolerance)
        yield from self.drive(target, tolerance=0.02, law="direct")  # the last centimetres, at the spot's precision
        yield from self.turn_towards(spot, tolerance=0.02)
        now = held_object_center(self.pose, self.robot.radius, rho)
        return bool(geometry.covers(Point(float(now[0]), float(now[1]))))

    def _release_goal(self, obj: int, region: str, prefer_centroid: bool = True) -> np.ndarray | None:
        """The centroid of ``region`` if the combined disk fits there (known and sensed obstacles; other
        objects are Fix mode's business), else a free spot of the region for the object, or None."""
        geometry = self.knowledge.workspace.region(region)
        rho = float(self.radii[obj])
        free = self.grasp_free_space()
        if prefer_centroid:
            centroid = np.asarray(geometry.centroid, dtype=float)
            if bool(free.contains(centroid)[0]) and float(free.clearance(centroid)[0]) >= rho:
                return centroid
        others = [j for j in range(len(self.names)) if j != obj]
        return choose_release_spot(free, geometry.geometry, self.pose[:2], [self.belief.mean[j] for j in others],
                                   [float(self.radii[j]) for j in others], rho, self.rng)

    def settle_in_region(self, obj: int, region: str, margin: float = 0.02) -> Act[bool]:
        """True when the held object's centre is in ``region`` with its disk free, turning in place first if needed.

        The centre while turning is ``x + (r + ρ) e(ψ)`` with ``x`` fixed; the heading chosen is the one
        nearest the current among 72 whose centre lies in the region shrunk by ``margin``, such that the
        object's disk stays free (known and sensed obstacles, other objects' estimates) at every 5° of
        the turn.
        """
        yield from self.pause("release spot")
        geometry = self.knowledge.workspace.region(region).geometry
        rho = float(self.radii[obj])
        reach = self.robot.radius + rho
        others = estimated_disks(self.names, self.belief, self.radii, exclude=(obj,))
        free = self.knowledge.workspace.free_space(rho, [*self.memory.planning_obstacles(), *others])
        x, psi = self.pose[:2].copy(), float(self.pose[2])
        centre = x + reach * np.array([math.cos(psi), math.sin(psi)])
        if geometry.covers(Point(float(centre[0]), float(centre[1]))) and bool(free.contains(centre)[0]):
            return True
        inside = geometry.buffer(-margin)
        if inside.is_empty:  # narrower than twice the margin
            inside = geometry
        step = math.radians(5.0)
        for k in sorted(range(-36, 37), key=abs):
            if k == 0:
                continue
            target = psi + k * step
            arc = psi + np.linspace(0.0, k * step, abs(k) + 1)
            path = x + reach * np.column_stack([np.cos(arc), np.sin(arc)])
            if not inside.contains(Point(float(path[-1, 0]), float(path[-1, 1]))) or not np.all(free.contains(path)):
                continue
            yield from self.turn_towards(x + np.array([math.cos(target), math.sin(target)]), tolerance=0.02)
            now = held_object_center(self.pose, self.robot.radius, rho)
            return bool(geometry.covers(Point(float(now[0]), float(now[1]))))
        return False

    # ------------------------------------------------------------------ the mission
    def _mission(self) -> Act[None]:
        """The whole mission (module docstring); ends with :attr:`status` and :attr:`reason` set."""
        failures: list[str] = []
        try:
            symbolic = SymbolicController(self.knowledge.task, self.names, self.knowledge.region_names)
            self.symbolic = symbolic
        except TaskInfeasible as exc:
            self.status, self.reason = MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}"
            return
        except RipOptError as exc:
            self.status, self.reason = MissionStatus.INVALID_TASK, f"the task cannot be used: {exc}"
            return
        status, reason = MissionStatus.ERROR, ""
        try:
            while True:
                if symbolic.is_satisfied(self.params.n_cycles):
                    status, reason = MissionStatus.SUCCESS, "the task is satisfied"
                    break
                action = symbolic.next_action()
                if action is None:
                    status, reason = MissionStatus.SUCCESS, "the task is satisfied"
                    break
                outcome = yield from self._execute(action)
                if outcome.ok:
                    self.log.letter(self.time, action.letter, self.log.last_index, fix=False)
                    symbolic.report_success(action)
                else:
                    logger.info("action %s failed: %s", action.atom, outcome.reason)
                    failures.append(f"{action.atom} at t={self.time:.1f} s: {outcome.reason}")
                    symbolic.report_failure(action)
        except TaskInfeasible as exc:
            status, reason = MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}" + (
                f" (failed: {'; '.join(failures)})" if failures else "")
        except MissionTimeout as exc:
            status, reason = MissionStatus.TIMEOUT, str(exc)
        except MissionAborted as exc:
            status, reason = MissionStatus.ABORTED, str(exc)
        except RipOptError as exc:
            status, reason = MissionStatus.ERROR, f"{type(exc).__name__}: {exc}"
        if status is MissionStatus.SUCCESS and not symbolic.word_accepted(self.params.n_cycles):
            status = MissionStatus.WORD_REJECTED
            reason = ("the controller's plan is done but the task's automaton does not accept the executed word "
                      + " ".join(str(w) for w in self.log.word))
        self.status, self.reason = status, reason

    def _execute(self, action: Action) -> Act[Outcome]:
        obj = self.names.index(action.obj)
        index = self.log.begin()
        start_time = self.time
        mark = self.log.mark()
        if action.kind == "grasp":
            outcome = yield from self.grasp(obj)
            self.log.end(index, self.log.grasp_record(index, action.atom, action.obj, start_time, self.time, outcome,
                                                      mark, fix=False))
        else:
            region = str(action.region)
            outcome = yield from self.release(obj, region)
            self.log.end(index, ActionRecord(index, action.atom, ActionKind.RELEASE, action.obj, region,
                                             start_time, self.time, outcome.ok, outcome.reason))
        if not outcome.ok:
            self.log.failed(outcome)
        return outcome
