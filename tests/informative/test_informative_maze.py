"""Probabilistic completeness in practice: a maze whose object is visible from a single corridor."""

from __future__ import annotations

import numpy as np

from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativeTreePlanner, path_is_free
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import PolygonObstacle, SightChecker, Workspace


def _box(name, x0, y0, x1, y1):
    return PolygonObstacle(name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)))


# Three corridors joined at alternate ends (an S): bottom (y < 1.9), middle, top (y > 4.1).
MAZE = Workspace(((0, 0), (8, 0), (8, 6), (0, 6)), (_box("a", 0.0, 1.9, 6.5, 2.1), _box("b", 1.5, 3.9, 8.0, 4.1)))
OBJECT = np.array([7.0, 5.0])
CAMERA = Camera(sensing_range=2.5)
RADIUS = 0.25


def test_object_is_visible_only_from_the_top_corridor():
    """The premise of the test, checked on a grid: every cell that sees the object lies in the top corridor."""
    xs, ys = np.meshgrid(np.linspace(0.3, 7.7, 75), np.linspace(0.3, 5.7, 55))
    pts = np.column_stack([xs.ravel(), ys.ravel()])
    free = MAZE.free_space(RADIUS)
    pts = pts[free.contains(pts)]
    seen = CAMERA.visibility(pts, OBJECT[None], SightChecker([o.geometry for o in MAZE.obstacles]))[:, 0]
    assert seen.any() and np.all(pts[seen, 1] > 4.1)


def test_planner_finds_the_single_corridor_in_95_percent_of_seeds():
    belief = Belief.from_priors(["m"], [OBJECT], [np.eye(2) * 0.2])
    params = TreePlannerParams(stop_at_first=True, time_budget=3.0, max_iterations=10**6)
    planner = InformativeTreePlanner(MAZE, CAMERA, params, robot_radius=RADIUS, object_radii={"m": 0.2})
    free = MAZE.free_space(RADIUS)
    found = 0
    for seed in range(40):
        plan = planner.plan((1.0, 1.0), belief, "m", seed=seed)
        if plan.localised:
            found += 1
            assert plan.waypoints[-1, 1] > 4.1
            moving = np.r_[True, np.any(np.diff(plan.waypoints, axis=0) != 0, axis=1)]
            assert path_is_free(plan.waypoints[moving], free)
    assert found >= 38
