"""Carrying through doors (issue 17): the door sweep, the footprint route and the indoor flat.

References: the clearance of the robot and of the carried object is recomputed from the trace with
shapely against the true geometry (known and unknown obstacles, the boundary, the other objects); the
footprint route's poses are checked the same way at fine samples along every drive and turn; the
door widths a route must (not) pass follow from the footprint's radii.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from long_tests import first_seed_always
from shapely.geometry import Polygon

from rip_opt.agent.carry_route import Footprint, StepKind, footprint_spaces, plan_carry_route
from rip_opt.sim import run_mission
from rip_opt.world import load_scenario
from rip_opt.world.indoor import door_world
from rip_opt.world.scenario import Scenario


def trace_clearances(scenario: Scenario, result: object) -> tuple[float, float]:
    """Smallest clearance of the robot disk and of the carried object's disk over the trace."""
    trace = result.trace  # type: ignore[attr-defined]
    boundary = Polygon(scenario.workspace.boundary)
    walls = shapely.union_all([o.geometry for o in scenario.all_obstacles])
    radii = np.array([o.radius for o in scenario.objects])

    def clearance(points: np.ndarray, r: np.ndarray | float, others: list[np.ndarray]) -> np.ndarray:
        pts = shapely.points(points)
        d = np.minimum(shapely.distance(walls, pts), shapely.distance(boundary.exterior, pts))
        d = np.where(shapely.contains(boundary, pts), d, -np.inf) - r
        for centres, rad in others:
            d = np.minimum(d, np.linalg.norm(points - centres, axis=1) - rad - r)
        return d

    held = trace.holding
    n_obj = len(scenario.objects)
    robot_others = []
    for j in range(n_obj):
        free = held != j  # a held object touches the gripper by design
        if free.any():
            robot_others.append((trace.object_positions[:, j], np.where(free, radii[j], -np.inf)))
    robot = float(clearance(trace.poses[:, :2], scenario.robot.radius, robot_others).min())
    carried = math.inf
    idx = np.flatnonzero(held >= 0)
    if idx.size:
        centres = trace.object_positions[idx, held[idx]]
        others = []
        for j in range(n_obj):
            mask = held[idx] != j
            others.append((trace.object_positions[idx, j], np.where(mask, radii[j], -np.inf)))
        carried = float(clearance(centres, radii[held[idx]], others).min())
    return robot, carried


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("door", [0.8, 0.9, 1.0, 1.2])
def test_door_sweep_succeeds_with_nonnegative_clearance(door: float, seed: int) -> None:
    scenario = door_world(door)
    result = run_mission(scenario, seed=seed)
    assert result.success, result.summary()
    robot, carried = trace_clearances(scenario, result)
    assert robot >= 0.0 and carried >= 0.0, (robot, carried, result.summary())
    assert math.isfinite(carried)  # the object was carried through the door


def _sample_route(start: np.ndarray, steps: tuple, footprint: Footprint) -> np.ndarray:
    """Poses every ≤ 1 cm / 0.5° along the route."""
    pose = np.asarray(start, dtype=float)
    out = [pose]
    for step in steps:
        end = np.asarray(step.end, dtype=float)
        if step.kind is StepKind.DRIVE:
            n = max(2, int(abs(step.amount) / 0.01) + 1)
            for t in np.linspace(0, 1, n)[1:]:
                out.append(np.array([*(pose[:2] + t * (end[:2] - pose[:2])), pose[2]]))
        else:
            n = max(2, int(abs(step.amount) / math.radians(0.5)) + 1)
            for t in np.linspace(0, 1, n)[1:]:
                out.append(np.array([pose[0], pose[1], pose[2] + t * step.amount]))
        pose = end
    return np.array(out)


@pytest.mark.parametrize(("door", "resolution"), [(0.62, 0.05), (0.8, 0.1), (0.9, 0.1)])
def test_footprint_route_passes_a_door_it_fits_through(door: float, resolution: float) -> None:
    scenario = door_world(door)
    fp = Footprint(0.25, 0.2, 0.02)
    geoms = [o.geometry for o in scenario.workspace.obstacles]
    robot_free, object_free = footprint_spaces(scenario.workspace.boundary_geometry, geoms, fp)
    start = np.array([7.5, 2.0, 0.3])
    route = plan_carry_route(robot_free, object_free, fp, start, (1.2, 6.6), 0.1, 0.5, 1.5, resolution=resolution)
    assert route.found, route.status
    poses = _sample_route(start, route.steps, fp)
    reach = fp.reach
    objects = poses[:, :2] + reach * np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    walls = shapely.union_all(geoms)
    ring = scenario.workspace.boundary_geometry.exterior
    for centres, radius in ((poses[:, :2], fp.robot_radius), (objects, fp.object_radius)):
        pts = shapely.points(centres)
        d = np.minimum(shapely.distance(walls, pts), shapely.distance(ring, pts)) - radius
        assert d.min() >= fp.margin - 1e-3, d.min()
    # The route ends with the controlled point x + ρ e(ψ) at the goal.
    last = poses[-1]
    controlled = last[:2] + fp.object_radius * np.array([math.cos(last[2]), math.sin(last[2])])
    assert np.linalg.norm(controlled - (1.2, 6.6)) <= 0.1 + 1e-9
    # It crossed the wall (x = 5) through the door.
    assert poses[0, 0] > 5 > poses[-1, 0]


def test_no_footprint_route_through_a_door_narrower_than_the_robot() -> None:
    # 2 (r + m) = 0.54 m > 0.5 m: the robot's own disk cannot pass, whatever the heading.
    scenario = door_world(0.5)
    fp = Footprint(0.25, 0.2, 0.02)
    geoms = [o.geometry for o in scenario.workspace.obstacles]
    robot_free, object_free = footprint_spaces(scenario.workspace.boundary_geometry, geoms, fp)
    route = plan_carry_route(robot_free, object_free, fp, np.array([7.5, 2.0, 0.0]), (1.2, 6.6), 0.1, 0.5, 1.5)
    assert not route.found


@pytest.mark.slow
@pytest.mark.parametrize("seed", first_seed_always((0, 1)))  # about 30 s a seed
def test_indoor_flat_rearrangement_succeeds(seed: int) -> None:
    scenario = load_scenario("indoor_flat")
    result = run_mission(scenario, seed=seed)
    assert result.success, result.summary()
    robot, carried = trace_clearances(scenario, result)
    assert robot >= 0.0 and carried >= 0.0, (robot, carried)
    assert [a.atom for a in result.actions if not a.fix][-1].startswith("release(m2")
