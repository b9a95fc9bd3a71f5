"""Value types of a finished mission: the trace, the collision and the result; the agent's records re-exported."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from rip_opt.agent.outcome import FailureKind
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


def describe_pauses(pauses: Sequence[Pause]) -> str:
    """``pauses: n (t s in all; what: count, …)`` — the declared pauses by what they were for."""
    kinds = Counter(what.split(" (")[0] for p in pauses for what in p.what.split("; "))
    parts = ", ".join(f"{what}: {n}" for what, n in kinds.most_common())
    return f"pauses: {len(pauses)} ({sum(p.duration for p in pauses):.2f} s in all" + (f"; {parts})" if parts else ")")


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
    started); ``world`` (the world it ran in: ``"sim"``, the built-in one, or ``"irsim"``); ``latency`` (the
    agent's compute per control period while moving: median, p99, max, periods above the budget) and
    ``pauses`` (work done with the robot stopped: planning, routes, release spots).  A team's
    result (docs/concepts/teams.md#running-a-team) also
    names its ``robots`` and holds each robot's own result in ``members``; its ``word`` is the team's word
    (letters ``{a, a@robot}``), its ``actions`` every robot's records (atoms ``a@robot``) by end time, its
    ``trace`` the first robot's.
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
    world: str = "sim"
    latency: Latency | None = None
    pauses: tuple[Pause, ...] = ()
    robots: tuple[str, ...] = ()
    members: tuple[MissionResult, ...] = ()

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
            f"scenario {self.scenario} (seed {self.seed}, world {self.world}): "
            f"{'SUCCESS' if self.success else 'FAILED'} — {self.reason}",
            f"simulated {self.sim_time:.1f} s in {self.wall_time:.2f} s wall "
            f"({self.sim_time / max(self.wall_time, 1e-9):.0f}x real time), path {self.path_length:.2f} m",
            self._clearance_line()
            + (f"; COLLISION: {self.collision.describe()}" if self.collision is not None else ""),
            "word: " + (" ".join(str(w) for w in self.word) if self.word else "(empty)"),
            f"replans: {len(self.replans)}, Fix-mode moves: {self.fix_moves}, "
            f"safety-filter interventions: {self.filter_interventions}, solver failures: {self.filter_failures}"
            + (f", brakes: {len(self.brakes)}" if self.brakes else ""),
        ]
        if self.latency is not None and self.latency.periods:
            lines.append(f"compute per control period while moving: {self.latency.describe()}; "
                         f"{describe_pauses(self.pauses)}")
        lines.append("actions:")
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


__all__ = ["ActionKind", "ActionRecord", "BrakeEvent", "Collision", "FailureKind", "FixEvent", "Latency",
           "MissionResult", "MissionStatus", "Pause", "PlanRecord", "ReplanCondition", "ReplanEvent", "Trace",
           "WordLetter"]
