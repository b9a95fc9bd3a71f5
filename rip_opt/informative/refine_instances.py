"""Seeded planning instances for comparing tree and refined plans (benchmarks, notebook, tests).

An instance is a corridor-shaped workspace ``[0, L] × [0, H]`` with the start near the left end, one
object to grasp near the right end and a few random obstacles (boxes and disks) in between, sized so
that the tree needs about ``horizon`` moves of length ``step`` to bring the object within range.  It
also wraps a scenario (:meth:`PlanningInstance.from_scenario`) so ``front`` runs through the same code.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import shapely

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle, Obstacle, PolygonObstacle
from rip_opt.world.workspace import Workspace


@dataclass(frozen=True, eq=False)
class PlanningInstance:
    """What one planning call needs: world, camera, belief, start, radii and the object to grasp."""

    name: str
    workspace: Workspace
    camera: Camera
    belief: Belief
    start: np.ndarray
    robot_radius: float
    object_radii: Mapping[str, float]
    object_id: str

    @classmethod
    def from_scenario(cls, scenario: Scenario, object_id: str | None = None) -> PlanningInstance:
        """The first grasp of a scenario (``object_id``, default its first object) on the known map."""
        name = scenario.objects[0].name if object_id is None else object_id
        scenario.object(name)
        return cls(scenario.name, scenario.workspace, Camera.for_robot(scenario.robot),
                   Belief.from_scenario(scenario), np.array(scenario.robot.start_pose[:2]),
                   scenario.robot.radius, {o.name: o.radius for o in scenario.objects}, name)


def random_instance(
    seed: int,
    horizon: int = 10,
    *,
    step: float = 0.5,
    sensing_range: float = 3.0,
    robot_radius: float = 0.25,
    object_radius: float = 0.2,
    n_obstacles: int = 3,
) -> PlanningInstance:
    """A seeded instance (module docstring); the same seed gives the same instance."""
    if horizon < 1 or n_obstacles < 0:
        raise PlanningError(f"horizon must be >= 1 and n_obstacles >= 0, got {horizon} and {n_obstacles}")
    rng = np.random.default_rng(seed)
    distance = sensing_range + 0.8 * step * horizon
    length = distance + 2.5
    height = float(rng.uniform(5.0, 7.0))
    start = np.array([1.0, float(rng.uniform(1.0, height - 1.0))])
    mean = np.array([1.0 + distance, float(rng.uniform(1.0, height - 1.0))])
    keep_clear = [shapely.Point(*start).buffer(robot_radius + 0.4), shapely.Point(*mean).buffer(object_radius + 1.0)]
    obstacles: list[Obstacle] = []
    for j in range(200):
        if len(obstacles) >= n_obstacles:
            break
        center = np.array([rng.uniform(2.0, length - 1.5), rng.uniform(0.8, height - 0.8)])
        if rng.uniform() < 0.5:
            half = rng.uniform(0.2, 0.8, size=2)
            lo, hi = center - half, center + half
            candidate: Obstacle = PolygonObstacle(f"box{j}", ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]),
                                                              (lo[0], hi[1])))
        else:
            candidate = CircleObstacle(f"disk{j}", (float(center[0]), float(center[1])), float(rng.uniform(0.2, 0.6)))
        if any(candidate.geometry.intersects(g) for g in keep_clear):
            continue
        if any(candidate.geometry.distance(o.geometry) < 2.5 * robot_radius for o in obstacles):
            continue
        obstacles.append(candidate)
    workspace = Workspace(((0.0, 0.0), (length, 0.0), (length, height), (0.0, height)), tuple(obstacles))
    variance = float(rng.uniform(0.1, 0.4))
    correlation = float(rng.uniform(-0.5, 0.5))
    aspect = float(rng.uniform(0.6, 1.0))
    cov = variance * np.array([[1.0, correlation * math.sqrt(aspect)], [correlation * math.sqrt(aspect), aspect]])
    belief = Belief.from_priors(["m1"], mean[None, :], [cov])
    return PlanningInstance(f"random-{seed}-F{horizon}", workspace, Camera(sensing_range), belief, start,
                            robot_radius, {"m1": object_radius}, "m1")
