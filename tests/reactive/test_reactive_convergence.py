"""Convergence and safety of the closed loop in seeded random worlds that satisfy the separation
assumptions (disjoint dilated polygons, strongly convex well separated unknown obstacles).

The unicycle is integrated exactly (circular arcs, dt = 0.05 s) under the full controller (field +
CBF-QP filter) with range sensing of the unknown obstacles; the clearance of the robot disk is
computed independently with shapely at every step.  Success = the robot centre within the arrive
tolerance of the goal before the time limit.

Safety is required of every run; arrival of 95 %.  The sampled law is not convergent everywhere: where
Dh is strongly anisotropic (singular values ~13 and ~0.6 inside a collar) the model heading ``Dh e``
swings by more than 90° between two poses one control period apart, the linear input changes sign
each period and the robot is caught in a period-2 oscillation (world 24 from both of its starts with
the exact DAQP filter; with Clarabel's answers, which differ from the exact ones by ~1e-9, that world
arrives and the trajectories elsewhere agree, so which runs end in such a cycle depends on rounding).
"""

from __future__ import annotations

import numpy as np
import shapely

from rip_opt.params.controller import ControllerParams
from rip_opt.reactive import ReactiveController, integrate_unicycle, sense
from rip_opt.reactive.random_worlds import random_world

N_WORLDS = 30
STARTS_PER_WORLD = 2
DT = 0.05
T_MAX = 60.0
V_MAX, OMEGA_MAX, RANGE = 0.5, 1.5, 3.0


def clearance(position: np.ndarray, radius: float, workspace: object, obstacles: list) -> float:
    """Reference clearance with plain shapely: distance to the boundary and to every obstacle, minus r."""
    p = shapely.Point(float(position[0]), float(position[1]))
    outline = getattr(workspace, "boundary_geometry", workspace)
    wall = outline.exterior.distance(p) if outline.contains(p) else -outline.exterior.distance(p)
    gaps = [g.distance(p) if not g.contains(p) else -g.exterior.distance(p)
            for g in (getattr(o, "geometry", o) for o in obstacles)]
    return float(min([wall, *gaps]) - radius)


def _run(seed: int, trial: int) -> tuple[bool, float, float]:
    world = random_world(seed)
    params = ControllerParams()
    ctl = ReactiveController(world.workspace, world.robot_radius, V_MAX, OMEGA_MAX, RANGE, params)
    rng = np.random.default_rng(10_000 + seed if trial == 0 else 20_000 + 100 * seed + trial)
    pose = np.array([*world.start, rng.uniform(-np.pi, np.pi)])
    worst = clearance(pose[:2], world.robot_radius, world.workspace, world.obstacles)
    for _ in range(int(T_MAX / DT)):
        seen = sense(pose, world.familiar, (), world.convex, np.empty((0, 2)), np.empty(0), params.n_rays, RANGE)
        step = ctl.step(pose, seen.world, world.goal)
        assert np.all(np.isfinite(step.command))
        assert abs(step.command[0]) <= V_MAX + 1e-9 and abs(step.command[1]) <= OMEGA_MAX + 1e-9
        if step.arrived:
            break
        pose = integrate_unicycle(pose, step.command, DT)
        worst = min(worst, clearance(pose[:2], world.robot_radius, world.workspace, world.obstacles))
    reached = float(np.linalg.norm(pose[:2] - world.goal)) <= params.arrive_tolerance
    return reached, worst, float(np.linalg.norm(pose[:2] - world.goal))


def test_unicycle_reaches_the_goal_safely_in_random_worlds():
    runs = [(seed, trial) for seed in range(N_WORLDS) for trial in range(STARTS_PER_WORLD)]
    results = [_run(seed, trial) for seed, trial in runs]
    reached = [r[0] for r in results]
    worst = [r[1] for r in results]
    failures = [(run, r[2]) for run, r in zip(runs, results, strict=True) if not r[0]]
    assert min(worst) >= 0.0, f"collision: minimum clearance {min(worst):.4f} m"
    assert np.mean(reached) >= 0.95, f"{len(failures)} of {len(runs)} runs did not arrive: {failures}"
