"""A team of agents: one task, one belief, one coordinator (docs/concepts/teams.md#the-team-runtime).

* :class:`SharedBelief` — the one joint Gaussian of every object's centre the team keeps.  Each robot's
  camera readings go through the same Joseph-form update (:meth:`Belief.update` with the reading robot's
  camera), so two robots reading an object give the posterior one robot taking both readings would.
* :class:`TeamMember` — an :class:`~rip_opt.agent.Agent` whose actions come from the coordinator instead
  of its own symbolic controller, whose ``belief`` is the team's, and whose Fix-mode steps are letters of
  the team's word (``{a, a@robot}``).  It sees a teammate (and what the teammate carries) as a disk grown by
  the distance a teammate can move in one period, and takes half of the pair's barrier (the other half is
  the teammate's).  Between actions it stands still, or backs away from a teammate that
  comes closer than :data:`YIELD_DISTANCE` (the idle robot yields).
* :class:`TeamCoordinator` — holds the :class:`~rip_opt.symbolic.team.TeamController`, gives actions to
  idle robots (the greedy auction on estimated finish time: travel at ``v_max`` to the object's estimate
  or the region, plus :data:`PLANNING_ESTIMATE` when the object still needs localising), takes their
  reports, re-allocates a failed action, and ends the team's mission (a robot still busy then stops at its
  next period): success when the team's word is
  accepted, ``deadlock`` when nothing is left to allocate and a robot's last failure was a stall (no
  progress), ``infeasible`` otherwise — a typed end, never a hang.

What a robot's informative planner assumes of its teammates: nothing about their future readings (each
plans on the shared belief as it is); the shared belief does take every teammate's readings as they come,
so replanning conditions see them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rip_opt.agent.agent import Act, Agent, MissionTimeout
from rip_opt.agent.fix_mode import MissionAborted
from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Observation, ObstacleKind
from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.agent.records import ActionKind, ActionRecord, MissionStatus
from rip_opt.belief import Belief
from rip_opt.errors import RipOptError, TaskInfeasible
from rip_opt.reactive import integrate_unicycle
from rip_opt.reactive.gripping import held_object_center
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.symbolic.actions import Action, Admission, WordStep
from rip_opt.symbolic.team import TeamAction, TeamController
from rip_opt.world.shapes import CircleObstacle

PLANNING_ESTIMATE = 10.0
"""Seconds added to the estimate of a grasp whose object still needs localising (``det Σ > ε``)."""
GUARD = 0.02
"""Clearance (m) to a teammate's grown disk below which a period that closes in further is braked."""
YIELD_DISTANCE = 0.6
"""An idle robot backs away from a teammate whose disk comes closer than this (m, between the disks)."""


class TeamStopped(RipOptError):
    """The coordinator ended the team's mission (a teammate's failure, timeout or error) while this robot was
    busy: it stops at its next period."""


class SharedBelief:
    """The team's one joint Gaussian (module docstring)."""

    def __init__(self, belief: Belief) -> None:
        self.belief = belief


class TeamMember(Agent):
    """One robot of a team (module docstring).

    Parameters
    ----------
    name : str
        The robot's name (its qualified atoms are ``a@name``).
    knowledge : Knowledge
        What this robot is given (its own robot spec; the team's task).
    coordinator : TeamCoordinator
        The team's coordinator.
    rng : numpy.random.Generator
        The generator the agent draws from.
    """

    def __init__(self, name: str, knowledge: Knowledge, coordinator: TeamCoordinator,
                 rng: np.random.Generator) -> None:
        self.name = name
        self.coordinator = coordinator
        self.shared = coordinator.shared
        super().__init__(knowledge, rng=rng)
        self.lag = 0.0  # set by the coordinator: how far a teammate may move in one period (m)
        self.teammate_disks: list[tuple[np.ndarray, float]] = []
        self.team_brakes = 0
        self.held_back = False

    def _take(self, observation: Observation) -> None:
        super()._take(observation)
        if observation.scan is not None:
            self.teammate_disks = [(np.array(seen.shape.center, dtype=float), float(seen.shape.radius))
                                   for seen in observation.recognised
                                   if seen.kind is ObstacleKind.ROBOT and isinstance(seen.shape, CircleObstacle)]

    def _team_clearance(self, pose: np.ndarray) -> float:
        """Smallest clearance of this robot's disk and carried object to the teammates' disks grown by the lag."""
        bodies = [(pose[:2], self.robot.radius)]
        if self.holding is not None:
            rho = float(self.radii[self.holding])
            bodies.append((held_object_center(pose, self.robot.radius, rho), rho))
        return min((float(np.linalg.norm(c - b)) - rb - rt - self.lag for b, rb in bodies
                    for c, rt in self.teammate_disks), default=np.inf)

    def apply(self, v: float, omega: float, scan: bool = True) -> Act[None]:
        """:meth:`Agent.apply` behind the team's last guard: a period that would bring this robot or what it
        carries closer than :data:`GUARD` to a teammate's grown disk, and closer than now, is braked (open-loop
        manoeuvres such as a planned carry through a door do not pass the safety filter)."""
        if self.coordinator.end is not None:
            raise TeamStopped(self.coordinator.end[1])
        self.held_back = False
        if (v or omega) and self.teammate_disks:
            after = integrate_unicycle(self.pose, (v, omega), self.params.dt)
            now, then = self._team_clearance(self.pose), self._team_clearance(after)
            if then < GUARD and then < now:
                self.team_brakes += 1
                self.held_back = True
                v, omega = 0.0, 0.0
        yield from super().apply(v, omega, scan)

    def sense(self) -> SensedWorld:
        """:meth:`Agent.sense`, with every teammate's disk (and what it carries) grown by :attr:`lag`: the scan
        shows it where it was, and it moves during the period too (docs/concepts/teams.md#safety-between-robots)."""
        sensed = super().sense()
        share = sensed.movable_share
        if share is None or self.lag <= 0.0:
            return sensed
        grown = sensed.movable_radii + np.where(share < 1.0, self.lag, 0.0)
        return SensedWorld.from_checked_parts(sensed.mapped_polygons, sensed.convex_obstacles,
                                              sensed.movable_centers, grown, sensed.scan, share)

    @property
    def belief(self) -> Belief:
        return self.shared.belief

    @belief.setter
    def belief(self, value: Belief) -> None:
        self.shared.belief = value

    def _mission(self) -> Act[None]:
        """Wait for an action, do it, report it; until the coordinator ends the team's mission."""
        self.symbolic = _MemberWord(self)
        status, reason = MissionStatus.ERROR, ""
        try:
            while True:
                end = self.coordinator.end
                if end is not None:
                    status, reason = end
                    break
                action = self.coordinator.assignment(self.name)
                if action is None:
                    yield from self._wait()
                    continue
                outcome = yield from self._execute(action)
                if outcome.ok:
                    self.log.letter(self.time, action.letter, self.log.last_index, fix=False)
                    self.coordinator.completed(self.name, action)
                else:
                    self.coordinator.failed(self.name, action, outcome)
        except TeamStopped:
            assert self.coordinator.end is not None
            status, reason = self.coordinator.end
        except TaskInfeasible as exc:
            status, reason = MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}"
            self.coordinator.stop(status, f"{self.name}: {reason}")
        except MissionTimeout as exc:
            status, reason = MissionStatus.TIMEOUT, str(exc)
            self.coordinator.stop(status, f"{self.name}: {reason}")
        except MissionAborted as exc:
            status, reason = MissionStatus.ABORTED, str(exc)
            self.coordinator.stop(status, f"{self.name}: {reason}")
        except RipOptError as exc:
            status, reason = MissionStatus.ERROR, f"{type(exc).__name__}: {exc}"
            self.coordinator.stop(status, f"{self.name}: {reason}")
        self.status, self.reason = status, reason

    def _wait(self) -> Act[None]:
        """One period idle: stand still, or back away from a teammate closer than :data:`YIELD_DISTANCE`."""
        me = self.pose[:2]
        nearest: tuple[float, np.ndarray] | None = None
        for centre, radius in self.teammate_disks:
            gap = float(np.linalg.norm(centre - me)) - self.robot.radius - radius
            if gap < YIELD_DISTANCE and (nearest is None or gap < nearest[0]):
                nearest = (gap, centre)
        if nearest is None:
            yield from self.apply(0.0, 0.0, scan=True)
            return
        away = me - nearest[1]
        norm = float(np.linalg.norm(away))
        if norm < 1e-9:
            yield from self.apply(0.0, 0.0, scan=True)
            return
        goal = me + 0.5 * away / norm
        sensed = self.sense()
        holding = None if self.holding is None else float(self.radii[self.holding])
        field_map = self.staged_field_map(sensed, holding, self.controlled_point())  # the budget, as in a drive
        step = self.controller.step(self.pose, sensed, goal[None, :], holding, field_map=field_map)
        yield from self.apply(float(step.command[0]), float(step.command[1]))

    def estimate(self, action: Action) -> float:
        """Seconds this robot needs for ``action`` from where it is (the auction's bid)."""
        me = self.pose[:2]
        if action.kind == "grasp":
            j = self.names.index(action.obj)
            goal = np.asarray(self.belief.mean[j], dtype=float)
            extra = PLANNING_ESTIMATE if self.belief.marginal_det(j) > self.knowledge.planner.epsilon else 0.0
        else:
            region = self.knowledge.workspace.region(str(action.region))
            c = region.geometry.centroid
            goal, extra = np.array([c.x, c.y]), 0.0
        return float(np.linalg.norm(goal - me)) / self.robot.v_max + extra


class _MemberWord:
    """The symbolic side of Fix mode in a team: this robot's steps as letters of the team's word."""

    def __init__(self, member: TeamMember) -> None:
        self.member = member

    def _moves(self, steps: Sequence[WordStep]) -> list[Action | None]:
        moves: list[Action | None] = []
        for step in steps:
            if not step.letter:
                moves.append(None)
                continue
            action = Action.from_atom(next(iter(step.letter)))
            if action is None:
                raise RipOptError(f"a Fix step {set(step.letter)} is not an action")
            moves.append(action)
        return moves

    def admits(self, steps: Sequence[WordStep]) -> Admission:
        return self.member.coordinator.team.admits_private(self.member.name, self._moves(steps))

    def execute(self, step: WordStep) -> None:
        team = self.member.coordinator.team
        (move,) = self._moves([step])
        if move is None:
            team.put_down(self.member.name, None, planned=False)
        else:
            team.complete(self.member.name, move, planned=False)


@dataclass
class TeamEvent:
    """One coordinator decision, for the log: at ``time`` robot ``robot`` got, finished or failed ``action``."""

    time: float
    robot: str
    action: str
    what: str
    detail: str = ""


class TeamCoordinator:
    """The team planner at run time (module docstring).

    Parameters
    ----------
    team : TeamController
        The team's task controller.
    belief : Belief
        The prior (becomes the :class:`SharedBelief`).
    """

    def __init__(self, team: TeamController, belief: Belief) -> None:
        self.team = team
        self.shared = SharedBelief(belief)
        self.members: dict[str, TeamMember] = {}
        self.end: tuple[MissionStatus, str] | None = None
        self.events: list[TeamEvent] = []
        self.completion_times: list[float] = []
        self._last_failure: dict[str, FailureKind | None] = {}
        self._tried: tuple[int, int, tuple[str, ...]] | None = None

    def join(self, member: TeamMember) -> None:
        self.members[member.name] = member
        fastest = max(m.robot.v_max for m in self.members.values())
        for m in self.members.values():
            m.lag = 2.0 * fastest * m.params.dt  # the teammate's period and its reaction to this one

    def now(self) -> float:
        return max((m.time for m in self.members.values()), default=0.0)

    def _key(self) -> tuple[int, int, tuple[str, ...]]:
        """What an allocation depends on: the team's word, its failures and who runs what (not the poses)."""
        return len(self.team.word), len(self.team.failures), tuple(sorted(self.team.running))

    def assignment(self, robot: str) -> Action | None:
        """The action robot ``robot`` runs now (allocating first when it has none and the team's state changed
        since the last allocation: nothing else can make a new action admissible)."""
        if robot not in self.team.running and self.end is None and self._key() != self._tried:
            self._allocate()
        return self.team.running.get(robot)

    def _allocate(self) -> None:
        idle = [r for r in self.team.robots if r not in self.team.running]
        picked = self.team.allocate(idle, lambda robot, action: self.members[robot].estimate(action))
        self._record(picked)
        self._check_end()
        self._tried = self._key()

    def _record(self, picked: Sequence[TeamAction]) -> None:
        for chosen in picked:
            self.events.append(TeamEvent(self.now(), chosen.robot, chosen.action.atom, "assigned"))

    def _check_end(self) -> None:
        if self.end is not None or self.team.running:
            return
        if self.team.satisfied():
            self.end = (MissionStatus.SUCCESS, "the team's word satisfies the task")
            return
        picked = self.team.allocate(list(self.team.robots), lambda robot, action: self.members[robot].estimate(action))
        if picked:
            self._record(picked)
            return
        stalls = [r for r, kind in self._last_failure.items() if kind is FailureKind.STALLED]
        if stalls:
            self.end = (MissionStatus.DEADLOCK, f"deadlock: robot(s) {', '.join(stalls)} made no progress and no "
                                                f"other allocation is left; {self.team.stuck_reason()}")
        else:
            self.end = (MissionStatus.INFEASIBLE, self.team.stuck_reason())

    def completed(self, robot: str, action: Action) -> None:
        self.team.complete(robot, action)
        self.completion_times.append(self.members[robot].time)
        self._last_failure[robot] = None
        self.events.append(TeamEvent(self.members[robot].time, robot, action.atom, "completed"))
        self._check_end()

    def failed(self, robot: str, action: Action, outcome: Outcome) -> None:
        self.team.fail(robot, action, outcome.reason)
        self._last_failure[robot] = outcome.cause
        self.events.append(TeamEvent(self.members[robot].time, robot, action.atom, "failed", outcome.reason))
        self._allocate()

    def stop(self, status: MissionStatus, reason: str) -> None:
        if self.end is None:
            self.end = (status, reason)

    @property
    def word(self) -> tuple[frozenset[str], ...]:
        """The team's executed word: completed actions (and Fix steps) in completion order."""
        return tuple(self.team.word)


def team_action_record(member: str, record: ActionRecord) -> ActionRecord:
    """``record`` with the robot's name in its atom (``grasp(m1)@r1``), for the team's action log."""
    if record.kind in (ActionKind.GRASP, ActionKind.RELEASE) and "@" not in record.atom:
        return replace(record, atom=f"{record.atom}@{member}")
    return record


__all__ = ["SharedBelief", "TeamAction", "TeamCoordinator", "TeamMember"]
