"""What the robot knows before it starts: the :class:`Knowledge` an :class:`~rip_opt.agent.Agent` is built from.

A :class:`~rip_opt.world.scenario.Scenario` holds two things: what the robot is given (the known map, the
regions, the objects' names, radii and priors, the robot spec, the task, the parameters) and the truth
(unknown obstacles, true object positions).  :meth:`Knowledge.from_scenario` keeps the first and drops the
second, so the agent cannot read the truth by construction (docs/concepts/agent-and-worlds.md#knowledge).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rip_opt.belief import Belief
from rip_opt.errors import ScenarioError
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams
from rip_opt.world.scenario import RobotSpec, Scenario
from rip_opt.world.workspace import Workspace


@dataclass(frozen=True)
class ObjectPrior:
    """A movable object as the robot knows it: ``name``, disk ``radius`` and the prior mean of its centre."""

    name: str
    radius: float
    prior_mean: tuple[float, float]


@dataclass(frozen=True, eq=False)
class Knowledge:
    """The robot's a-priori knowledge (module docstring).

    Parameters
    ----------
    name : str
        The mission's name (the scenario's).
    workspace : Workspace
        Boundary, known obstacles and regions.
    objects : tuple of ObjectPrior
        The movable objects' names, radii and prior means.
    prior_covariance : ndarray
        The joint prior covariance ``Σ0`` ``(2N, 2N)`` of the objects' centres.
    robot : RobotSpec
        The robot (radius, limits, start pose, camera and sensing range).
    task : str
        The LTL task.
    planner, refine, controller, mission : TreePlannerParams, RefineParams, ControllerParams, MissionParams
        The parameter tables.
    """

    name: str
    workspace: Workspace
    objects: tuple[ObjectPrior, ...]
    prior_covariance: np.ndarray
    robot: RobotSpec
    task: str
    planner: TreePlannerParams = field(default_factory=TreePlannerParams)
    refine: RefineParams = field(default_factory=RefineParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    mission: MissionParams = field(default_factory=MissionParams)

    def __post_init__(self) -> None:
        cov = np.array(self.prior_covariance, dtype=float)
        n = 2 * len(self.objects)
        if cov.shape != (n, n):
            raise ScenarioError(f"the prior covariance must be {n} x {n} for {len(self.objects)} objects, "
                                f"got {cov.shape}")
        cov.setflags(write=False)
        object.__setattr__(self, "prior_covariance", cov)

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> Knowledge:
        """The part of ``scenario`` the robot is given: everything but the unknown obstacles and true positions."""
        objects = tuple(ObjectPrior(o.name, float(o.radius), (float(o.prior_mean[0]), float(o.prior_mean[1])))
                        for o in scenario.objects)
        return cls(scenario.name, scenario.workspace, objects, scenario.prior_covariance(), scenario.robot,
                   scenario.task, scenario.planner, scenario.refine, scenario.controller, scenario.mission)

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.workspace.regions)

    @property
    def planning_radius(self) -> float:
        """The disk the planner keeps clear, ``r + field_margin`` (as :attr:`Scenario.planning_radius`)."""
        return float(self.robot.radius + self.controller.field_margin)

    def prior_belief(self) -> Belief:
        """The joint Gaussian the robot starts from: the prior means and ``Σ0``."""
        means = np.array([o.prior_mean for o in self.objects], dtype=float).reshape(-1, 2)
        return Belief(self.object_names, means, np.array(self.prior_covariance))
