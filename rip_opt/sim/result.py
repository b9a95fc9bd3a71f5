"""Value types of a simulated mission: events, per-grasp statistics, the trace and the result (DESIGN §8)."""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rip_opt.sim.outcome import FailureKind

if TYPE_CHECKING:  # annotations only: importing the result types loads neither the filter nor the planner
    from rip_opt.formulations.cbf_qp import FilterStatus
    from rip_opt.informative.plan import PlanStatus


class MissionStatus(str, enum.Enum):
    """How a mission ended (``MissionResult.status``); a ``str`` so ``status == "success"`` works.

    ``SUCCESS`` requires the automaton to accept the executed word and no collision; ``INFEASIBLE``:
    the symbolic controller has no plan left (every failure is listed in the reason); ``COLLISION``:
    the robot or the carried object had negative clearance (``MissionResult.collision`` says where and
    when); ``TIMEOUT``: the simulated-time limit; ``ABORTED``: the robot ended in a state the symbolic
    controller cannot know (e.g. it lost its object); ``INVALID_TASK`` / ``INVALID_SCENARIO``: bad
    input; ``WORD_REJECTED``: the controller's plan is done but its automaton does not accept the
    executed word (a guard against bookkeeping errors: never expected); ``ERROR``: an internal error.
    """

    SUCCESS = "success"
    INFEASIBLE = "infeasible"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    ABORTED = "aborted"
    INVALID_TASK = "invalid_task"
    INVALID_SCENARIO = "invalid_scenario"
    WORD_REJECTED = "word_rejected"
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


class ActionKind(str, enum.Enum):
    """Kind of an executed action: the symbolic ``grasp``/``release`` and Fix mode's put-down."""

    GRASP = "grasp"
    RELEASE = "release"
    DISASSEMBLE = "disassemble"

    def __str__(self) -> str:
        return self.value


class ReplanCondition(str, enum.Enum):
    """Why the informative planner was asked again (paper §VI-B (i)–(iii), plus our own
    ``UNREACHABLE_WAYPOINT``: the reactive controller made no progress toward ``w(k)``)."""

    UNCERTAINTY = "uncertainty"
    MEAN_SHIFT = "mean_shift"
    INVALID_WAYPOINT = "invalid_waypoint"
    UNREACHABLE_WAYPOINT = "unreachable_waypoint"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class ReplanEvent:
    """The reactive layer asked the informative planner again.

    ``condition`` is the paper's (i) ``"uncertainty"``, (ii) ``"mean_shift"`` or (iii) ``"invalid_waypoint"``,
    or ``"unreachable_waypoint"`` (our addition: the reactive controller made no progress toward ``w(k)``).
    """

    time: float
    object: str
    condition: ReplanCondition
    waypoint_index: int
    position: tuple[float, float]
    detail: str


@dataclass(frozen=True)
class FixEvent:
    """Fix mode: ``blocker`` was moved from ``start`` to ``destination`` so ``blocked_action`` could go on."""

    time: float
    blocked_action: str
    blocker: str
    start: tuple[float, float]
    destination: tuple[float, float]
    reason: str


@dataclass(frozen=True)
class Collision:
    """The first sample with negative clearance: ``body`` (``"robot"`` or the carried object's name)
    overlapped ``obstacle`` (an obstacle's or object's name, or ``"boundary"``) by ``−clearance`` m at
    ``time`` with its centre at ``position``."""

    time: float
    body: str
    obstacle: str
    clearance: float
    position: tuple[float, float]

    def describe(self) -> str:
        return (f"{self.body} overlaps {self.obstacle} by {-self.clearance:.3f} m at t={self.time:.2f} s, "
                f"centre ({self.position[0]:.2f}, {self.position[1]:.2f})")


@dataclass(frozen=True)
class WordLetter:
    """One letter of the executed word: the atoms true when the action at ``action_index`` finished at
    ``time`` (``{grasp(o)}``, ``{release(o, r)}``, or ``∅`` for a put-down outside every region);
    ``fix`` marks Fix-mode steps."""

    time: float
    letter: frozenset[str]
    action_index: int
    fix: bool = False

    def __str__(self) -> str:
        return "{" + ", ".join(sorted(self.letter)) + "}" if self.letter else "∅"


@dataclass(frozen=True)
class BrakeEvent:
    """The safety filter's answer was refused (failed, non-finite or out of bounds) and the robot braked."""

    time: float
    position: tuple[float, float]
    filter_status: FilterStatus


@dataclass(frozen=True)
class PlanRecord:
    """One call of the informative planner (and its refinement) during a grasp."""

    time: float
    object: str
    status: PlanStatus
    source: str
    n_waypoints: int
    tree_cost: float
    final_cost: float
    tree_time: float
    refine_status: str
    refine_time: float
    iterations: int
    nodes: int


@dataclass(frozen=True)
class ActionRecord:
    """One manipulation action as executed: symbolic actions and Fix mode's ``disassemble`` alike."""

    index: int
    atom: str
    kind: ActionKind
    object: str
    region: str | None
    start_time: float
    end_time: float
    success: bool
    reason: str
    fix: bool = False
    replans: tuple[ReplanEvent, ...] = ()
    plans: tuple[PlanRecord, ...] = ()
    det_at_grasp: float | None = None
    truth_in_3sigma: bool | None = None


@dataclass(frozen=True, eq=False)
class Trace:
    """Sampled trajectory of the run, for plots and animations.

    ``poses`` ``(T, 3)``; ``action_index`` ``(T,)`` (index into the action log, −1 while idle);
    ``holding`` ``(T,)`` (object index or −1); ``object_positions`` ``(T, N, 2)`` (truth);
    ``belief_times``/``belief_means``/``belief_covariances``: snapshots of the online belief at waypoints,
    grasps and releases; ``sensed_obstacles``: names of the unknown obstacles sensed by the end, with the
    shapes the robot built of them (vertex arrays).
    """

    times: np.ndarray
    poses: np.ndarray
    action_index: np.ndarray
    holding: np.ndarray
    object_positions: np.ndarray
    object_names: tuple[str, ...]
    belief_times: np.ndarray
    belief_means: np.ndarray
    belief_covariances: np.ndarray
    sensed_obstacles: tuple[tuple[str, np.ndarray], ...] = ()
    planned_paths: tuple[tuple[float, np.ndarray], ...] = ()


@dataclass(frozen=True, eq=False)
class MissionResult:
    """Outcome of :func:`rip_opt.run_mission`.

    Fields: ``scenario`` and ``seed`` (what ran), ``success``, ``status`` and ``reason`` (how it
    ended, and why), ``actions`` (the action log, Fix-mode actions included, each with its replanning
    events and planner calls), ``replans`` and ``fixes`` (all replanning and Fix events in time
    order), ``min_clearance`` (smallest clearance to each obstacle and object, m), ``path_length``
    (m), ``sim_time`` and ``wall_time`` (s), ``trace`` (the sampled trajectory, see :class:`Trace`),
    ``filter_interventions`` and ``filter_failures`` (safety-filter statistics), ``notes`` (remarks of
    the run), ``word`` (the executed word, one letter per finished action), ``collision`` (the first
    negative clearance, if any), ``brakes`` (refused filter answers) and ``causes`` (kinds of the
    failures met); ``task`` (the LTL task that ran, overrides included; empty when the run never
    started).
    """

    scenario: str
    seed: int
    success: bool
    status: MissionStatus
    reason: str
    actions: tuple[ActionRecord, ...]
    replans: tuple[ReplanEvent, ...]
    fixes: tuple[FixEvent, ...]
    min_clearance: Mapping[str, float]
    path_length: float
    sim_time: float
    wall_time: float
    trace: Trace
    filter_interventions: int = 0
    filter_failures: int = 0
    notes: tuple[str, ...] = field(default_factory=tuple)
    word: tuple[WordLetter, ...] = ()
    collision: Collision | None = None
    brakes: tuple[BrakeEvent, ...] = ()
    causes: tuple[FailureKind, ...] = ()
    task: str = ""

    def __post_init__(self) -> None:
        # A private copy (a plain dict so results stay picklable for process pools).
        object.__setattr__(self, "min_clearance", dict(self.min_clearance))
        object.__setattr__(self, "status", MissionStatus(self.status))
        if self.success and (self.status is not MissionStatus.SUCCESS or self.collision is not None):
            raise ValueError(f"a {self.status.value} mission cannot be a success")

    @property
    def letters(self) -> tuple[frozenset[str], ...]:
        """The executed word's letters in order (Fix steps included)."""
        return tuple(w.letter for w in self.word)

    @property
    def fix_moves(self) -> int:
        """Fix-mode moves: objects Fix mode carried somewhere and put down (one :class:`FixEvent` each).

        The one count of Fix mode that the summary, the figures and the viewers show; each move takes a
        grasp and a put-down, so the action log holds more Fix-mode actions than moves.
        """
        return len(self.fixes)

    @property
    def min_clearance_overall(self) -> float:
        return min(self.min_clearance.values()) if self.min_clearance else float("inf")

    @property
    def grasps(self) -> tuple[ActionRecord, ...]:
        return tuple(a for a in self.actions if a.kind == "grasp" and a.success)

    def _clearance_line(self) -> str:
        """The smallest clearance to the world (boundary, obstacles) and to the movable objects, apart: a
        clearance near 0 to an object is the gripper's contact with the object it grasps, not a near miss."""
        objects = set(self.trace.object_names)
        world = {k: v for k, v in self.min_clearance.items() if k not in objects}
        movable = {k: v for k, v in self.min_clearance.items() if k in objects}
        parts = []
        if world:
            name = min(world, key=world.__getitem__)
            parts.append(f"{world[name]:.3f} m to the world (to {name})")
        if movable:
            name = min(movable, key=movable.__getitem__)
            parts.append(f"{movable[name]:.3f} m to the movable objects (to {name}; about 0 is the gripper "
                         "touching the object it grasps)")
        return "minimum clearance " + ("; ".join(parts) if parts else "(no samples)")

    def summary(self) -> str:
        """A human-readable multi-line summary."""
        lines = [
            f"scenario {self.scenario} (seed {self.seed}): {'SUCCESS' if self.success else 'FAILED'} — {self.reason}",
            f"simulated {self.sim_time:.1f} s in {self.wall_time:.2f} s wall "
            f"({self.sim_time / max(self.wall_time, 1e-9):.0f}x real time), path {self.path_length:.2f} m",
            self._clearance_line()
            + (f"; COLLISION: {self.collision.describe()}" if self.collision is not None else ""),
            "word: " + (" ".join(str(w) for w in self.word) if self.word else "(empty)"),
            f"replans: {len(self.replans)}, Fix-mode moves: {self.fix_moves}, "
            f"safety-filter interventions: {self.filter_interventions}, solver failures: {self.filter_failures}"
            + (f", brakes: {len(self.brakes)}" if self.brakes else ""),
            "actions:",
        ]
        for a in self.actions:
            mark = "ok " if a.success else "FAIL"
            tag = " [Fix]" if a.fix else ""
            extra = f" det={a.det_at_grasp:.2e}" if a.det_at_grasp is not None else ""
            lines.append(f"  {a.index:2d} {mark} {a.atom}{tag} t={a.start_time:.1f}–{a.end_time:.1f}s{extra}"
                         + ("" if a.success else f": {a.reason}"))
            for ev in a.replans:
                lines.append(f"       replan ({ev.condition}) at waypoint {ev.waypoint_index} "
                             f"({ev.position[0]:.2f}, {ev.position[1]:.2f}): {ev.detail}")
        return "\n".join(lines)
