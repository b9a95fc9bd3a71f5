"""The fallbacks of a stalled carry and where Fix mode puts an object aside.

References: the unicycle's exact arc (:func:`rip_opt.reactive.integrate_unicycle`) run forward and then
with every input negated in the reverse order must come back to each pose it passed (what
:meth:`rip_opt.agent.Agent.retrace` relies on); two rooms joined by a hallway, built here, where a disk
in the hallway visibly cuts the free space in two; the footprint lattice on a hallway closed by the
3-σ disk of an unlocalised object and open with that spread bounded, each route checked again with shapely on its own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon, box

from rip_opt.agent.carry_route import CAPS, Footprint, StepKind, footprint_spaces, plan_carry_route
from rip_opt.agent.placement import choose_out_of_way_spot, keeps_connected
from rip_opt.reactive import integrate_unicycle
from rip_opt.world.workspace import FreeSpace

#: Two 3 m × 3 m rooms joined by a hallway 0.6 m wide and 1 m long (x ∈ [3, 4], y ∈ [1.2, 1.8]).
ROOMS = Polygon([(0, 0), (3, 0), (3, 1.2), (4, 1.2), (4, 0), (7, 0), (7, 3), (4, 3), (4, 1.8), (3, 1.8),
                 (3, 3), (0, 3)])
HALLWAY = box(3.0, 1.2, 4.0, 1.8)


@pytest.mark.parametrize("seed", range(5))
def test_reversed_periods_retrace_the_path_exactly(seed: int) -> None:
    rng = np.random.default_rng(seed)
    dt = 0.05
    inputs = np.column_stack([rng.uniform(-0.5, 0.5, 200), rng.uniform(-1.5, 1.5, 200)])
    inputs[rng.random(200) < 0.2, 0] = 0.0  # turns in place
    inputs[rng.random(200) < 0.2, 1] = 0.0  # straight drives
    poses = [np.array([1.0, 2.0, 0.3])]
    for v, omega in inputs:
        poses.append(integrate_unicycle(poses[-1], (float(v), float(omega)), dt))
    pose = poses[-1]
    for k in range(len(inputs) - 1, -1, -1):
        pose = integrate_unicycle(pose, (-float(inputs[k, 0]), -float(inputs[k, 1])), dt)
        assert pose[:2] == pytest.approx(poses[k][:2], abs=1e-9)
        assert math.remainder(float(pose[2] - poses[k][2]), 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_a_disk_in_the_hallway_cuts_the_free_space_and_one_in_a_room_does_not() -> None:
    passage = FreeSpace(ROOMS, [], 0.15)
    assert len(getattr(passage.region, "geoms", [passage.region])) == 1
    assert not keeps_connected(passage, np.array([3.5, 1.5]), 0.1)
    assert keeps_connected(passage, np.array([1.5, 1.5]), 0.1)
    assert keeps_connected(passage, np.array([5.5, 2.0]), 0.1)
    # a disk at a room's corner cuts off no piece the disk fits in
    assert keeps_connected(passage, np.array([0.3, 0.3]), 0.1)


def test_a_spot_out_of_the_way_is_not_in_the_hallway() -> None:
    free = FreeSpace(ROOMS, [], 0.15)
    passage = FreeSpace(ROOMS, [], 0.2)
    robot = np.array([3.5, 1.5])  # standing in the hallway: the nearest spots are in it
    plain = choose_out_of_way_spot(free, robot, np.array([0.5, 0.5]), np.array([0.5, 2.5]), [], [], [], 0.25,
                                   np.random.default_rng(0), keep_out=0.3)
    assert plain is not None and HALLWAY.buffer(0.3).covers(Point(*plain))  # without the rule: beside the robot
    spot = choose_out_of_way_spot(free, robot, np.array([0.5, 0.5]), np.array([0.5, 2.5]), [], [], [], 0.25,
                                  np.random.default_rng(0), keep_out=0.3, passage=passage, extent=0.3)
    assert spot is not None
    # the object anywhere within 0.3 m of the spot leaves a way for the 0.2 m disk from room to room
    cut = passage.region.difference(Point(*spot).buffer(0.3 + 0.2))
    part = next(g for g in getattr(cut, "geoms", [cut]) if g.covers(Point(1.0, 1.5)))
    assert part.covers(Point(6.0, 1.5))


def _route_is_free(route: object, start: np.ndarray, fp: Footprint, obstacles: list[Polygon]) -> bool:
    """Every drive's swept robot and object disks and every turn's object positions keep off ``obstacles``
    and inside the rooms (shapely, independently of the lattice's own spaces)."""
    pose = start
    inside = ROOMS
    for step in route.steps:  # type: ignore[attr-defined]
        end = np.asarray(step.end)
        if step.kind is StepKind.DRIVE:
            e = np.array([math.cos(pose[2]), math.sin(pose[2])])
            for a, b, radius in ((pose[:2], end[:2], fp.robot_radius),
                                 (pose[:2] + fp.reach * e, end[:2] + fp.reach * e, fp.object_radius)):
                swept = LineString([tuple(a), tuple(b)]).buffer(radius) if np.any(a != b) else Point(*a).buffer(radius)
                if not inside.buffer(1e-9).covers(swept) or any(swept.intersects(o) for o in obstacles):
                    return False
        else:
            for t in np.linspace(0.0, 1.0, 9):
                psi = pose[2] + t * step.amount
                c = Point(*(pose[:2] + fp.reach * np.array([math.cos(psi), math.sin(psi)]))).buffer(fp.object_radius)
                if not inside.buffer(1e-9).covers(c) or any(c.intersects(o) for o in obstacles):
                    return False
        pose = end
    return True


@pytest.mark.slow  # two footprint lattices over the whole map
def test_an_unlocalised_objects_three_sigma_disk_closes_the_hallway_and_the_bounded_one_does_not() -> None:
    fp = Footprint(0.1, 0.05, 0.02)
    start = np.array([1.5, 1.5, 0.0])
    goal = np.array([5.5, 1.5])
    centre, radius, sigma = (4.5, 1.5), 0.05, 0.2  # in front of the hallway's mouth in the right room
    routes = {}
    for cap in CAPS:
        disk = Point(*centre).buffer(radius + min(3.0 * sigma, cap))
        robot_free, object_free = footprint_spaces(ROOMS, [disk], fp)
        routes[cap] = (plan_carry_route(robot_free, object_free, fp, start, goal, 0.1, 0.5, 1.5, 0.1), disk)
    assert CAPS[0] == math.inf and not routes[CAPS[0]][0].found
    route, disk = routes[CAPS[1]]
    assert route.found and _route_is_free(route, start, fp, [disk])
    end = np.asarray(route.steps[-1].end)
    assert np.linalg.norm(end[:2] + fp.object_radius * np.array([math.cos(end[2]), math.sin(end[2])]) - goal) <= 0.1
