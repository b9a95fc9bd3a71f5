"""Guided approach: when the informative tree finds no path within its budget, drive to where it can.

Across rooms the tree, grown from the start with a budget of iterations, may not find a way through a
narrow door to where the object can be seen (a node must land in the door's free band, a set of
small measure for the sampled headings).  Then, before the grasp is reported failed, the runner
follows a shortest route in the known + sensed map (:func:`rip_opt.agent.routing.grid_route`, cell
``ROUTE_RESOLUTION``, robot
disk grown by the filter's margin and the route slack, the objects at their estimated disks) toward
the object's mean and stops at the first point of the route from which the mean lies within
``VIEW_FRACTION`` of the sensing range with a line of sight in that map; the tree is then grown again
from there.  That is the tree seeded along the route: the search over the informative part (which
measurements, from where) stays the tree's; only the transit through the map, which needs no
information, is left to the route.

Guarantee: the transit is a drive of the reactive controller with its CBF-QP filter (the same
safety as every other drive); the grasp is still reported failed when the route does not exist or
the second tree fails as well.  Each grasp uses this at most once.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Generator
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import LineString

from rip_opt.agent.estimates import estimated_disks
from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Command, Observation
from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.agent.routing import grid_route
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.belief import Belief
from rip_opt.params.mission import MissionParams
from rip_opt.world.scenario import RobotSpec

#: Grid cell of the route (m): fine enough for a door 0.1 m wider than the grown robot disk.
ROUTE_RESOLUTION = 0.05
#: The viewpoint is the first route point within this fraction of the sensing range of the mean.
VIEW_FRACTION = 0.8


class Guide(Protocol):
    """What :func:`route_to_view` needs of the agent: its map, belief, pose and a drive."""

    knowledge: Knowledge
    params: MissionParams
    robot: RobotSpec
    names: tuple[str, ...]
    radii: np.ndarray
    pose: np.ndarray
    time: float
    belief: Belief
    memory: SensedMap
    notes: list[str]

    def drive(self, targets: np.ndarray, tolerance: float | None = None, stall_time: float | None = None,
              max_time: float | None = None, law: str = "field") -> Generator[Command, Observation, Outcome]: ...


def route_to_view(runner: Guide, obj: int) -> Generator[Command, Observation, Outcome]:
    """Drive along a map route until object ``obj``'s mean is in view (module docstring)."""
    cp = runner.knowledge.controller
    body = runner.robot.radius + max(cp.margin, cp.lookahead) + runner.params.route_slack
    mean = np.asarray(runner.belief.mean[obj], dtype=float)
    others = estimated_disks(runner.names, runner.belief, runner.radii, exclude=(obj,))
    sensed = list(runner.memory.planning_obstacles())
    free = runner.knowledge.workspace.free_space(body, [*sensed, *others])
    reach = runner.robot.radius + float(runner.radii[obj])
    route = grid_route(free, runner.pose[:2], mean, resolution=ROUTE_RESOLUTION, snap=max(0.6, reach + 0.4))
    if route is None:
        return Outcome.failure(FailureKind.NO_ROUTE, "no route toward the object's estimate in the known map")
    walls = shapely.union_all([o.geometry for o in (*runner.knowledge.workspace.obstacles, *sensed)])
    limit = VIEW_FRACTION * runner.robot.sensing_range
    points = np.vstack([runner.pose[:2], route])
    dense = [points[0]]
    for a, b in itertools.pairwise(points):
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / 0.25))
        dense += [a + (b - a) * t for t in np.linspace(0, 1, n + 1)[1:]]
    for k, p in enumerate(dense):
        if float(np.linalg.norm(p - mean)) > limit:
            continue
        if not walls.is_empty and LineString([p, mean]).intersects(walls):
            continue
        if k == 0:  # in view already: a route does not help the tree
            return Outcome.failure(FailureKind.NO_ROUTE, "the object's estimate is in view from here already")
        targets = np.array(dense[1:k + 1])
        runner.notes.append(f"t={runner.time:.1f} s: no informative path from here; following a "
                            f"{len(targets)}-point map route to view {runner.names[obj]} from "
                            f"({p[0]:.2f}, {p[1]:.2f})")
        return (yield from runner.drive(targets, law="direct"))
    return Outcome.failure(FailureKind.NO_ROUTE, "no point of the map route sees the object's estimate")
