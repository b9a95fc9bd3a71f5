"""Worlds behind one small interface, and the audit every world keeps of what really happened.

A world owns the truth the agent never sees (docs/concepts/agent-and-worlds.md#worlds): it integrates the
robot's motion, casts the range sensor's beams, draws the camera's noise from the camera model, moves a
carried object with the gripper, and keeps its own audit: the clearance of the robot and of the carried
object to everything, the first collision, the sampled trajectory and every gripper event with where the
object really was.  :func:`rip_opt.sim.loop.run_agent` composes an agent with a world.

Protocol: ``reset(seed) -> Observation`` (``seed`` an integer or a ``numpy.random.Generator`` to draw the
world's noise from), ``step(command, dt) -> Observation`` (``dt = command.duration``: 0 for an
instantaneous gripper or camera request), ``collision()`` (the first collision so far, or None: cheap,
asked after every control period), ``audit() -> WorldAudit``, ``close()``.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from rip_opt.agent.messages import Command, Grasp, GripperResult, Observation, Release
from rip_opt.reactive.gripping import held_object_center
from rip_opt.sim.result import Collision
from rip_opt.world.workspace import Workspace


class GripperEventKind(str, enum.Enum):
    """A gripper event the world saw: a grasp that closed on the object, one that missed, a release."""

    GRASPED = "grasped"
    MISSED = "missed"
    RELEASED = "released"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class GripperEvent:
    """At ``time`` the gripper did ``kind`` with object ``object`` whose true centre was ``position``; for a
    release, ``region`` is the region whose polygon covers that centre (None outside every region)."""

    time: float
    kind: GripperEventKind
    object: str
    position: tuple[float, float]
    region: str | None = None

    @property
    def letter(self) -> frozenset[str] | None:
        """The letter of the task's word this event writes: ``{grasp(o)}``, ``{release(o, r)}`` or ``∅``
        for a release outside every region; None for a missed grasp (nothing changed)."""
        if self.kind is GripperEventKind.GRASPED:
            return frozenset({f"grasp({self.object})"})
        if self.kind is GripperEventKind.RELEASED:
            return frozenset() if self.region is None else frozenset({f"release({self.object}, {self.region})"})
        return None


@dataclass(frozen=True, eq=False)
class WorldAudit:
    """What a world saw of a run: ``world`` (its name), the first ``collision`` (robot or carried object),
    ``min_clearance`` per obstacle, object and the boundary, the samples (``times``, ``poses``, ``holding``
    as object index or −1, true ``object_positions``; one at the reset, one after each control period and
    one after each grasp request, at the same time as the sample before it) and the gripper events in
    order."""

    world: str
    collision: Collision | None
    min_clearance: Mapping[str, float]
    times: np.ndarray
    poses: np.ndarray
    holding: np.ndarray
    object_positions: np.ndarray
    object_names: tuple[str, ...]
    gripper_events: tuple[GripperEvent, ...] = field(default_factory=tuple)

    def letters(self) -> tuple[frozenset[str], ...]:
        """The word as the world saw it: one letter per successful grasp and per release."""
        return tuple(letter for e in self.gripper_events if (letter := e.letter) is not None)

    def true_position(self, name: str, time: float) -> np.ndarray:
        """Where object ``name`` really was at ``time``, before any gripper event at that time: the first
        sample at ``time``, else the last one before it."""
        k = self.object_names.index(name)
        row = int(np.searchsorted(self.times, time, side="left"))
        if row == len(self.times) or self.times[row] > time:
            row -= 1
        return np.array(self.object_positions[max(row, 0), k])


@dataclass(frozen=True)
class GripperAnswer:
    """What a gripper request did: the object held after it (index or None), the result the robot observes,
    the event for the audit (None for a refused request), and for a grasp that closed the contact point the
    object now sits at."""

    holding: int | None
    result: GripperResult
    event: GripperEvent | None
    contact: np.ndarray | None = None


def gripper_rule(request: Grasp | Release, time: float, pose: np.ndarray, positions: np.ndarray,
                 holding: int | None, names: tuple[str, ...], radii: np.ndarray, robot_radius: float,
                 tolerance: float, workspace: Workspace) -> GripperAnswer:
    """The gripper every world shares.  A grasp of object ``o`` closes on it when nothing is held and its true
    centre is within ``tolerance`` of the contact point ``x + (r + ρ) e(ψ)`` (the object then sits at the contact
    point), else it misses; a release leaves the held object where it is, in the region that covers its centre
    (:meth:`Workspace.region_at`).  A grasp while holding, of an unknown name, or a release with nothing held
    is refused."""
    if isinstance(request, Grasp):
        if holding is not None or request.name not in names:
            return GripperAnswer(holding, GripperResult.REFUSED, None)
        obj = names.index(request.name)
        contact = held_object_center(pose, robot_radius, float(radii[obj]))
        if float(np.linalg.norm(positions[obj] - contact)) > tolerance:
            position = (float(positions[obj][0]), float(positions[obj][1]))
            return GripperAnswer(None, GripperResult.MISSED,
                                 GripperEvent(time, GripperEventKind.MISSED, request.name, position))
        return GripperAnswer(obj, GripperResult.GRASPED, GripperEvent(time, GripperEventKind.GRASPED, request.name,
                                                                      (float(contact[0]), float(contact[1]))),
                             contact)
    if holding is None:
        return GripperAnswer(None, GripperResult.REFUSED, None)
    p = positions[holding]
    return GripperAnswer(None, GripperResult.RELEASED,
                         GripperEvent(time, GripperEventKind.RELEASED, names[holding], (float(p[0]), float(p[1])),
                                      workspace.region_at(p)))


class World(Protocol):
    """A world an agent can run in (module docstring)."""

    name: str

    def reset(self, seed: int | np.random.Generator) -> Observation: ...

    def step(self, command: Command, dt: float) -> Observation: ...

    def collision(self) -> Collision | None: ...

    def audit(self) -> WorldAudit: ...

    def close(self) -> None: ...
