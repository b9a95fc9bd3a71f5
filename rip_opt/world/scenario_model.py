"""The scenario's value types (:class:`Scenario`, :class:`RobotSpec`, :class:`PriorCorrelation`) and the
size limits every scenario obeys; the TOML reader is :mod:`rip_opt.world.scenario_reader`, the semantic
checks :mod:`rip_opt.world.scenario_checks` (the limits are tabled in :mod:`rip_opt.world.scenario`)."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rip_opt.errors import ScenarioError
from rip_opt.formulations._validation import show as _show
from rip_opt.formulations._validation import table_number
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams
from rip_opt.world.shapes import (
    MovableObject,
    Obstacle,
)
from rip_opt.world.workspace import Workspace

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass



#: Largest scenario file read (bytes).
MAX_FILE_BYTES = 2_000_000
#: Largest ``|x|`` or ``|y|`` of any point (m).
MAX_COORDINATE = 1_000.0
#: Largest side of the workspace's bounding box (m).
MAX_WORKSPACE_SIZE = 100.0
#: Largest magnitude of any other number of a scenario.
MAX_MAGNITUDE = 1e6
#: Smallest and largest eigenvalue of a prior covariance (m²).
MIN_VARIANCE = 1e-12
MAX_VARIANCE = 1e4
#: Most vertices in one polygon, and in all polygons of a scenario together.
MAX_VERTICES = 1_000
MAX_TOTAL_VERTICES = 5_000
#: Most known obstacles, and most unknown obstacles.
MAX_OBSTACLES = 100
#: Most movable objects; most regions.
MAX_OBJECTS = 20
MAX_REGIONS = 50
#: Longest scenario name; longest name of an obstacle, region or object; longest description (characters).
MAX_SCENARIO_NAME = 100
MAX_NAME = 64
MAX_DESCRIPTION = 10_000
#: Most robots in a team (``[[robots]]``).
MAX_ROBOTS = 8
#: Longest task formula (characters).
MAX_TASK_LENGTH = 10_000


# Value checks shared by the reader and the model types.

def _number(value: Any, where: str, positive: bool = False, limit: float = MAX_MAGNITUDE) -> float:
    return table_number(value, where, ScenarioError, limit=limit, positive=positive)


def _coordinate(value: float, where: str) -> float:
    if abs(value) > MAX_COORDINATE:
        raise ScenarioError(
            f"{where}: coordinate {value:g} is too large (at most {MAX_COORDINATE:g} m from the origin)")
    return value



@dataclass(frozen=True)
class RobotSpec:
    """The robot: start pose ``(x, y, ψ)``, disk radius, input limits and camera parameters.

    Every field is checked on construction (also through :func:`dataclasses.replace`): numbers must be
    real and finite, ``|value| ≤`` :data:`MAX_MAGNITUDE` (coordinates ``≤`` :data:`MAX_COORDINATE`),
    all but ``kappa`` positive; they are stored as plain floats.

    Parameters
    ----------
    start_pose : (float, float, float)
        ``(x, y, ψ)`` at the start (m, m, rad).
    radius : float
        Disk radius ``r`` (m).
    v_max, omega_max : float
        Bounds on ``|v|`` (m/s) and ``|ω|`` (rad/s).
    sensing_range : float
        Range of the camera and of the range sensor (m).
    sigma0, kappa : float
        Camera noise ``σ(d) = σ0 + κ d`` (see :class:`rip_opt.Camera`).

    Raises
    ------
    ScenarioError
        For values that are not real numbers, not finite, too large, or not positive (``kappa``:
        negative).
    """

    start_pose: tuple[float, float, float]
    radius: float
    v_max: float
    omega_max: float
    sensing_range: float
    sigma0: float = 0.01
    kappa: float = 0.05

    def __post_init__(self) -> None:
        pose = self.start_pose
        if isinstance(pose, (str, bytes)) or not isinstance(pose, (list, tuple, np.ndarray)) or len(pose) != 3:
            raise ScenarioError(f"robot.start: expected a list of 3 numbers [x, y, heading], got {_show(pose)}")
        x, y, heading = (_number(v, f"robot.start[{k}]") for k, v in enumerate(pose))
        _coordinate(x, "robot.start[0]")
        _coordinate(y, "robot.start[1]")
        object.__setattr__(self, "start_pose", (x, y, heading))
        for name in ("radius", "v_max", "omega_max", "sensing_range", "sigma0"):
            object.__setattr__(self, name, _number(getattr(self, name), f"robot.{name}", positive=True))
        kappa = _number(self.kappa, "robot.kappa")
        if kappa < 0:
            raise ScenarioError(f"robot.kappa: must be non-negative, got {kappa}")
        object.__setattr__(self, "kappa", kappa)


@dataclass(frozen=True)
class TeamRobot:
    """A robot of a team: its ``name`` (used by robot-qualified atoms such as ``grasp(o)@r1``) and ``spec``.

    ``[[robots]]`` in a scenario file: ``name`` and the keys of ``[robot]`` (docs/concepts/teams.md#scenarios).
    """

    name: str
    spec: RobotSpec


@dataclass(frozen=True)
class PriorCorrelation:
    """The cross-covariance ``Σ_ab = E[(p_a − μ_a)(p_b − μ_b)ᵀ]`` (2×2, m²) of two objects' prior positions.

    ``[[prior_correlations]]`` in a scenario file (``objects = ["a", "b"]``, ``cov = [[…], […]]``).  The
    joint prior is then ``Σ0 = [Σ_jk]`` with the objects' own ``prior_cov`` on the diagonal blocks, these
    blocks off it (``Σ_ba = Σ_abᵀ``) and zero elsewhere; it must be positive definite.  A correlated
    prior is what lets a reading of one object inform another (docs/concepts/informative-planning.md#the-tree: the
    Riccati map is joint).
    """

    objects: tuple[str, str]
    cov: tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class Scenario:
    """A complete problem instance: world, truth, robot, task and parameters.

    Parameters
    ----------
    name : str
        The scenario's name.
    workspace : Workspace
        Boundary, known obstacles and regions (what the robot is given).
    unknown_obstacles : tuple of Obstacle
        The obstacles of the truth the robot must discover.
    objects : tuple of MovableObject
        The movable objects with their truth and priors.
    robot : RobotSpec
        The robot.
    task : str
        The LTL task.
    description : str
        One line saying what the scenario shows.
    planner, refine, controller, mission : TreePlannerParams, RefineParams, ControllerParams, MissionParams
        The parameter tables.
    prior_correlations : tuple of PriorCorrelation
        Cross-covariances between objects' priors (default none: independent priors).
    robots : tuple of TeamRobot
        The team (``[[robots]]``); empty for a scenario with one ``[robot]`` (a team of one named ``r1``).
        ``robot`` is then the first team robot's spec.
    team_size : int, optional
        How many of ``robots`` run (the first ones; default all).
    """

    name: str
    workspace: Workspace
    unknown_obstacles: tuple[Obstacle, ...]
    objects: tuple[MovableObject, ...]
    robot: RobotSpec
    task: str
    description: str = ""
    planner: TreePlannerParams = field(default_factory=TreePlannerParams)
    refine: RefineParams = field(default_factory=RefineParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    mission: MissionParams = field(default_factory=MissionParams)
    prior_correlations: tuple[PriorCorrelation, ...] = ()
    robots: tuple[TeamRobot, ...] = ()
    team_size: int | None = None

    @property
    def team(self) -> tuple[TeamRobot, ...]:
        """The robots that run: the first ``team_size`` of ``robots``, or ``robot`` alone as ``r1``."""
        if not self.robots:
            return (TeamRobot("r1", self.robot),)
        return self.robots if self.team_size is None else self.robots[: self.team_size]

    def prior_covariance(self) -> np.ndarray:
        """The joint prior covariance ``Σ0`` ``(2N, 2N)`` of the objects (:class:`PriorCorrelation`)."""
        n = len(self.objects)
        cov = np.zeros((2 * n, 2 * n))
        index = {o.name: j for j, o in enumerate(self.objects)}
        for j, obj in enumerate(self.objects):
            cov[2 * j:2 * j + 2, 2 * j:2 * j + 2] = np.asarray(obj.prior_cov, dtype=float)
        for corr in self.prior_correlations:
            a, b = index[corr.objects[0]], index[corr.objects[1]]
            block = np.asarray(corr.cov, dtype=float)
            cov[2 * a:2 * a + 2, 2 * b:2 * b + 2] = block
            cov[2 * b:2 * b + 2, 2 * a:2 * a + 2] = block.T
        return cov

    @property
    def planning_radius(self) -> float:
        """The disk the planner keeps clear, ``r_plan = r + field_margin``: the robot's radius grown by the
        reactive field's margin (:attr:`ControllerParams.field_margin`), so the field can reach every
        waypoint the planner returns."""
        return float(self.robot.radius + self.controller.field_margin)

    @property
    def all_obstacles(self) -> tuple[Obstacle, ...]:
        """Known and unknown obstacles: the true world."""
        return (*self.workspace.obstacles, *self.unknown_obstacles)

    def object(self, name: str) -> MovableObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise ScenarioError(f"unknown object {name!r}; known objects: {[o.name for o in self.objects]}")

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.workspace.regions)
