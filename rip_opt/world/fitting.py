"""One definition of "an object fits in a region" for the loader, the release and Fix mode alike.

A release puts object ``i`` (radius ``ρ``) down with its centre at a spot ``p`` of region ``ℓ``; the robot
(radius ``r``) stands at ``x`` with ``‖p − x‖ = r + ρ`` and faces ``p``.  So a spot is usable when

    p ∈ ℓ,    B(p, ρ) ∩ O = ∅,    and some x on ∂B(p, r + ρ) has B(x, r) ∩ O = ∅,

for the obstacles ``O`` (and the workspace's outside).  The set of such spots is :func:`release_room`:
``ℓ ∩ F_ρ ∩ (F_r ⊕ B(r + ρ))`` with ``F_d`` the free space of a disk of radius ``d`` (the last term keeps the
spots within ``r + ρ`` of a free robot centre: every such spot has a free stance on its circle unless the
whole free cell of the robot lies strictly inside that circle, a cell smaller than the robot's own reach).
The loader refuses a region with no usable spot for the smallest object; the release picks its spot there.
"""

from __future__ import annotations

from collections.abc import Iterable

from shapely.geometry.base import BaseGeometry

from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace


def release_room(workspace: Workspace, region: BaseGeometry, robot_radius: float, object_radius: float,
                 extra_obstacles: Iterable[Obstacle] = ()) -> BaseGeometry:
    """The usable release spots of ``region`` for an object of ``object_radius`` (module docstring), among the
    known obstacles and ``extra_obstacles`` (sensed ones, other objects' disks)."""
    extra = tuple(extra_obstacles)
    objects = workspace.free_space(object_radius, extra).region
    robot = workspace.free_space(robot_radius, extra).region
    reach = robot.buffer(robot_radius + object_radius, quad_segs=16)
    return region.intersection(objects).intersection(reach)
