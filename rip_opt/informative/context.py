"""The planning context: what the tree planner and the refinement both plan in.

The map (workspace and sensed obstacles), the camera, the robot's and the objects' radii and whether
the objects' disks block the robot.  :class:`~rip_opt.informative.planner.InformativeTreePlanner`
holds one (:attr:`~rip_opt.informative.planner.InformativeTreePlanner.context`) and
:func:`~rip_opt.informative.refine.refine_in_context` refines a plan in it, so neither module needs the
other.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

from rip_opt.belief import Camera
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace


@dataclass(frozen=True, eq=False)
class PlanningContext:
    """The world a plan is made and refined in (values already checked by the planner)."""

    workspace: Workspace
    camera: Camera
    robot_radius: float
    object_radii: Mapping[str, float]
    sensed_obstacles: tuple[Obstacle, ...] = ()
    objects_as_obstacles: bool = True


class HasPlanningContext(Protocol):
    """Anything that carries a :class:`PlanningContext` (the tree planner does)."""

    @property
    def context(self) -> PlanningContext: ...
