"""The planner's view of the world for one planning call (DESIGN §3, §5).

* Obstacles for planning: the known map plus the sensed obstacles handed to the planner.
* Free space of the tree (waypoints and edges): those obstacles, plus — when
  ``objects_as_obstacles`` — the disks of every movable object at its mean ``μ_j`` (objects are
  obstacles to the robot while not held).
* Free space of the grasp point: the same without the target's own disk (the robot touches it there).
* Line of sight for the camera: the planning obstacles only (objects do not occlude, as in the
  camera model of the simulated truth).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.belief import Belief
from rip_opt.errors import PlanningError
from rip_opt.world.geometry import SightChecker
from rip_opt.world.shapes import QUAD_SEGMENTS, Obstacle
from rip_opt.world.workspace import FreeSpace, Workspace


@dataclass(frozen=True, eq=False)
class PlanningWorld:
    """Prepared geometry of one planning call."""

    tree_space: FreeSpace
    grasp_space: FreeSpace
    sight: SightChecker
    obstacle_geometries: tuple[BaseGeometry, ...]


def object_disks(belief: Belief, radii: Mapping[str, float], skip: int | None = None) -> list[BaseGeometry]:
    """Disks of radius ``ρ_j`` at the means ``μ_j`` (all objects but ``skip``)."""
    disks = []
    for j, name in enumerate(belief.names):
        if j == skip:
            continue
        x, y = belief.mean[j]
        disks.append(shapely.Point(float(x), float(y)).buffer(radii[name], quad_segs=QUAD_SEGMENTS))
    return disks


def build_world(
    workspace: Workspace,
    sensed_obstacles: Sequence[Obstacle],
    robot_radius: float,
    belief: Belief,
    radii: Mapping[str, float],
    target: int,
    objects_as_obstacles: bool,
) -> PlanningWorld:
    """The free spaces and the sight checker for planning toward object ``target``."""
    missing = [name for name in belief.names if name not in radii]
    if missing:
        raise PlanningError(f"no radius known for object(s) {missing}; pass object_radii for every object")
    geoms = tuple(o.geometry for o in (*workspace.obstacles, *sensed_obstacles))
    others = object_disks(belief, radii, skip=target) if objects_as_obstacles else []
    own = object_disks(belief, radii)[target:target + 1] if objects_as_obstacles else []
    boundary = workspace.boundary_geometry
    tree_space = FreeSpace(boundary, [*geoms, *others, *own], robot_radius)
    grasp_space = FreeSpace(boundary, [*geoms, *others], robot_radius) if objects_as_obstacles else tree_space
    return PlanningWorld(tree_space, grasp_space, SightChecker(geoms), geoms)
