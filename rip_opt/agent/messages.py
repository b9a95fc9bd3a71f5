"""What crosses between the robot's software and a world: one :class:`Observation` in, one :class:`Command` out.

Read like a robot's sensor and actuator messages (``LaserScan``, ``Twist``, a gripper action), so a bridge
to another simulator or to a robot is a thin adapter (docs/concepts/agent-and-worlds.md#observation-and-command):

* :class:`Observation` — time; the pose ``(x, y, ψ)`` (known exactly, as in the paper); the range scan
  (:class:`Scan`: world-frame beam angles, ranges, maximum range, and for each beam the index of the
  recognised obstacle it hit); the recognised obstacles (:class:`RecognisedObstacle`: the paper's semantic
  perception, the shape of every obstacle a beam of this scan hit, with a stable id); the camera readings
  (:class:`CameraReading`: an object's name and its position in the robot frame, noise drawn by the world
  from the camera model) when the last command asked for them; the gripper's state and the outcome of the
  last gripper request.
* :class:`Command` — ``(v, ω)`` for ``duration`` seconds, a gripper request (:class:`Grasp`,
  :class:`Release` or none), whether to read the camera, and whether the range scan is needed.  A command
  of duration 0 only asks for the gripper or the camera and the world answers it without advancing time
  (grasping, releasing and reading the camera are instantaneous in the paper's model); a moving command
  lasts one control period.  A *pausing* command (``pausing`` True: no motion, duration 0) declares a pause:
  the robot stands still while the agent does work that does not fit in a control period (a replan, a
  route); the world answers it at once, and the next command may come later than a period.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from rip_opt.errors import RipOptError
from rip_opt.world.shapes import Obstacle


class MessageError(RipOptError):
    """An observation or command that breaks its contract (non-finite pose, mismatched scan arrays, …)."""


class ObstacleKind(str, enum.Enum):
    """What the robot's perception recognised a beam's obstacle as.

    ``KNOWN``: part of the map the robot was given; ``FAMILIAR``: an unknown polygon of a familiar class,
    identified and localised whole once any beam hits it; ``CONVEX``: an unknown strongly convex obstacle,
    known to the planner only through the beams' hit points; ``MOVABLE``: one of the task's objects (its
    ``name`` is the object's), an obstacle while not held; ``ROBOT``: another robot.
    """

    KNOWN = "known"
    FAMILIAR = "familiar"
    CONVEX = "convex"
    MOVABLE = "movable"
    ROBOT = "robot"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True, eq=False)
class RecognisedObstacle:
    """An obstacle some beam of this scan hit: ``id`` (stable over the run; worlds number their obstacles in
    a fixed order), its ``name``, ``kind`` and ``shape`` (a polygon or a circle, world frame; None for the
    workspace's outline, which a world's sensor may see).  Familiar, convex and movable obstacles always
    carry their shape."""

    id: int
    name: str
    kind: ObstacleKind
    shape: Obstacle | None

    def __post_init__(self) -> None:
        if self.shape is None and self.kind not in (ObstacleKind.KNOWN, ObstacleKind.ROBOT):
            raise MessageError(f"a recognised {self.kind} obstacle needs its shape ({self.name!r})")


@dataclass(frozen=True, eq=False)
class Scan:
    """One sweep of the range sensor: beam ``k`` left at world angle ``angles[k]`` and returned ``ranges[k]``
    (``max_range`` when nothing was hit); ``hit[k]`` is the index into :attr:`Observation.recognised` of the
    obstacle it hit, or −1.  ``points`` (optional) are the beams' world-frame end points
    ``x + r_k (cos θ_k, sin θ_k)`` when the world has them already; :meth:`end_points` computes them else."""

    angles: np.ndarray
    ranges: np.ndarray
    hit: np.ndarray
    max_range: float
    points: np.ndarray | None = None

    def end_points(self, position: np.ndarray, beams: np.ndarray | None = None) -> np.ndarray:
        """World-frame end points of the beams (all, or those selected by ``beams``) from ``position``."""
        if self.points is not None:
            return self.points if beams is None else self.points[beams]
        angles = self.angles if beams is None else self.angles[beams]
        ranges = self.ranges if beams is None else self.ranges[beams]
        return position + ranges[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)


@dataclass(frozen=True)
class CameraReading:
    """A camera reading of object ``name``: its centre in the robot frame, ``y = Rot(ψ)ᵀ (p − x) + v``."""

    name: str
    position: tuple[float, float]


@dataclass(frozen=True)
class Grasp:
    """Close the gripper on object ``name`` (in front of the robot, at ``r + ρ`` from its centre)."""

    name: str


@dataclass(frozen=True)
class Release:
    """Open the gripper: the held object stays where it is."""


GripperRequest = Grasp | Release


class GripperResult(str, enum.Enum):
    """The outcome of the last gripper request: ``NONE`` (none asked yet), ``GRASPED``, ``MISSED`` (the
    gripper closed on nothing), ``RELEASED``, ``REFUSED`` (a request the gripper cannot do: grasp while
    holding, release while empty)."""

    NONE = "none"
    GRASPED = "grasped"
    MISSED = "missed"
    RELEASED = "released"
    REFUSED = "refused"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True, eq=False)
class Observation:
    """What the robot receives after each command (module docstring).  ``holding`` is the name of the
    object in the gripper, or None; ``gripper`` the outcome of the last gripper request."""

    time: float
    pose: np.ndarray
    scan: Scan | None = None
    recognised: tuple[RecognisedObstacle, ...] = ()
    camera: tuple[CameraReading, ...] = ()
    holding: str | None = None
    gripper: GripperResult = GripperResult.NONE

    def __post_init__(self) -> None:
        pose = self.pose if type(self.pose) is np.ndarray and self.pose.dtype == float else np.asarray(
            self.pose, dtype=float)
        pose = pose.reshape(-1)
        # one sum is finite exactly when every term is (barring overflow of huge terms: then test each)
        finite = pose.shape == (3,) and (math.isfinite(float(pose[0]) + float(pose[1]) + float(pose[2]) + self.time)
                                         or (bool(np.all(np.isfinite(pose))) and math.isfinite(self.time)))
        if not finite:
            raise MessageError(f"an observation needs a finite time and pose (x, y, psi), got {self.time!r}, "
                               f"{self.pose!r}")
        object.__setattr__(self, "pose", pose)
        scan = self.scan
        if scan is not None:
            n = scan.angles.shape[0]
            if scan.ranges.shape != (n,) or scan.hit.shape != (n,):
                raise MessageError(f"a scan needs angles, ranges and hit of one length, got {scan.angles.shape}, "
                                   f"{scan.ranges.shape}, {scan.hit.shape}")
            if n and int(scan.hit.max()) >= len(self.recognised):
                raise MessageError(f"a beam hit obstacle {int(scan.hit.max())}, but {len(self.recognised)} are "
                                   "recognised")


@dataclass(frozen=True)
class Command:
    """``(v, ω)`` applied for ``duration`` seconds, an optional gripper request, and a camera request.

    ``scan`` False says the agent will not use the range scan of this period (it turns in place or backs
    off); a world may then leave the scan out of the observation.  A command that asks for nothing (duration
    0, no request) is a request for a fresh observation, scan included.  ``pausing`` True says the robot
    stops and the agent computes for longer than a control period before its next command (a declared
    pause, module docstring): such a command asks for nothing else."""

    v: float = 0.0
    omega: float = 0.0
    duration: float = 0.0
    gripper: GripperRequest | None = None
    read_camera: bool = False
    scan: bool = True
    pausing: bool = False

    def __post_init__(self) -> None:
        # one sum is finite exactly when every term is (barring overflow of huge terms: then test each)
        if not (math.isfinite(self.v + self.omega + self.duration) or (
                math.isfinite(self.v) and math.isfinite(self.omega) and math.isfinite(self.duration))) \
                or not self.duration >= 0:
            raise MessageError(f"a command needs finite (v, omega) and a non-negative duration, got "
                               f"({self.v!r}, {self.omega!r}) for {self.duration!r} s")
        if self.pausing and (self.v or self.omega or self.duration or self.gripper is not None or self.read_camera):
            raise MessageError("a pausing command stops the robot and asks for nothing else (v = omega = 0, "
                               "duration 0, no gripper or camera request)")

    @property
    def moves(self) -> bool:
        """Whether the command advances time (a control period); else it is an instantaneous request."""
        return self.duration > 0

    @property
    def mode(self) -> str:
        """``"moving"`` (a control period), ``"pausing"`` (a declared pause) or ``"request"`` (instantaneous)."""
        return "moving" if self.duration > 0 else "pausing" if self.pausing else "request"

