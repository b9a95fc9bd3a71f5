"""The sensed hull of a convex obstacle, kept incrementally, against the hull of every hit point.

The agent's ``SensedMap`` keeps only the hull's vertices between calls (rip_opt.agent.sensed_map), fed by
the built-in world's observations.  The reference is
the construction from scratch: the convex hull of all hit points so far (rounded to 0.1 mm, duplicates
dropped), buffered and simplified.  The obstacles must be equal vertex for vertex.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import MultiPoint, Point

from rip_opt.agent import Command
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.world import load_scenario
from rip_opt.world.shapes import PolygonObstacle


def _from_scratch(name: str, chunks: list[np.ndarray], margin: float) -> PolygonObstacle:
    pts = np.unique(np.round(np.vstack(chunks), 4), axis=0)
    hull = shapely.simplify(MultiPoint(pts).convex_hull.buffer(margin, quad_segs=4), 0.005)
    return PolygonObstacle(name, tuple(map(tuple, np.asarray(hull.exterior.coords)[:-1])), familiar=False)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sensed_hulls_equal_the_hull_of_all_points_along_random_scans(seed: int) -> None:
    scenario = load_scenario("rearrangement")
    scenario = dataclasses.replace(scenario, controller=dataclasses.replace(scenario.controller, n_rays=90),
                                   objects=())
    world = BuiltinWorld(scenario)
    world.reset(0)
    memory = SensedMap(scenario.workspace)
    rng = np.random.default_rng(seed)
    blocked = shapely.unary_union([o.geometry for o in scenario.all_obstacles]).buffer(scenario.robot.radius)
    convex = [o for o in scenario.unknown_obstacles if not o.familiar]
    centres = [np.asarray(o.geometry.centroid.coords[0]) for o in convex]
    checks = 0
    for _ in range(400):
        c = centres[int(rng.integers(len(centres)))]
        q = c + rng.uniform(0.5, 2.8) * np.array([math.cos(a := rng.uniform(0, 2 * math.pi)), math.sin(a)])
        if blocked.contains(Point(q)) or not scenario.workspace.boundary_geometry.contains(Point(q)):
            continue
        world.pose = np.array([*q, rng.uniform(-math.pi, math.pi)])
        memory.observe(world.step(Command(), 0.0))
        if rng.random() < 0.3:
            got = {o.name: o for o in memory.planning_obstacles() if not o.familiar}
            names = dict(zip(sorted(memory.convex_points), memory.identified_names()[-len(memory.convex_points):],
                             strict=True))
            for k, chunks in memory.convex_points.items():
                if chunks:
                    name = names[k]
                    reference = _from_scratch(name, chunks, memory.hull_margin)
                    assert got[name] == reference
                    np.testing.assert_array_equal(np.asarray(got[name].vertices), np.asarray(reference.vertices))
                    checks += 1
    assert checks >= 50


@pytest.mark.parametrize("seed", range(20))
def test_hull_of_hull_vertices_and_new_points_is_the_hull_of_all(seed: int) -> None:
    # the fact the incremental hull rests on, as GEOS computes it: grid points (many collinear and
    # repeated), points on a circle (all extreme) and clustered points, added in chunks
    rng = np.random.default_rng(seed)
    kind = seed % 3
    core = np.empty((0, 2))
    every = []
    for _ in range(12):
        if kind == 0:
            chunk = rng.integers(0, 6, size=(rng.integers(1, 8), 2)) * 0.1
        elif kind == 1:
            a = rng.uniform(0, 2 * math.pi, rng.integers(1, 10))
            chunk = np.column_stack([2 + 0.3 * np.cos(a), 4 + 0.3 * np.sin(a)])
        else:
            chunk = rng.normal(5.0, 0.05, size=(rng.integers(1, 10), 2))
        chunk = np.round(chunk, 4)
        every.append(chunk)
        hull = MultiPoint(np.unique(np.vstack([core, chunk]), axis=0)).convex_hull
        reference = MultiPoint(np.unique(np.vstack(every), axis=0)).convex_hull
        assert hull.geom_type == reference.geom_type
        np.testing.assert_array_equal(shapely.get_coordinates(hull), shapely.get_coordinates(reference))
        core = np.unique(shapely.get_coordinates(hull), axis=0)


@pytest.mark.parametrize("seed", [0, 1])
def test_a_repeated_recognition_gives_what_a_full_parse_gives(seed: int) -> None:
    """``SensedMap.observe`` reuses its parse of the recognition when the world sends the same recognition
    object again; the reference parses every observation from scratch (the memo cleared before each).  Both
    must give the same sensed worlds, hit points, planning obstacles and scanned objects at every period,
    while holding nothing and while holding an object (whose disk is left out)."""
    scenario = load_scenario("rearrangement")
    world = BuiltinWorld(scenario)
    world.reset(0)
    kept, fresh = SensedMap(scenario.workspace), SensedMap(scenario.workspace)
    rng = np.random.default_rng(seed)
    repeats = 0
    last = None
    for period in range(300):
        if period == 150:
            world.holding = 0  # the gripper holds m1 from here on: its disk is not an obstacle
        v, w = rng.uniform(0.0, 0.3), rng.uniform(-0.8, 0.8)
        observation = world.step(Command(v=v, omega=w, duration=0.05), 0.05)
        if world.collision() is not None:
            break
        repeats += observation.recognised is last
        last = observation.recognised
        fresh._parsed = None
        a, b = kept.observe(observation), fresh.observe(observation)
        assert a.mapped_polygons == b.mapped_polygons and a.convex_obstacles == b.convex_obstacles
        for x, y in ((a.movable_centers, b.movable_centers), (a.movable_radii, b.movable_radii)):
            assert x.shape == y.shape and np.array_equal(x, y)
        assert (a.movable_share is None) == (b.movable_share is None)
        assert kept.scanned_objects() == fresh.scanned_objects()
        assert kept.planning_obstacles() == fresh.planning_obstacles()
        assert {k: len(v) for k, v in kept.convex_points.items()} == {k: len(v) for k, v in fresh.convex_points.items()}
    assert repeats > 50  # the memo was used


def test_the_same_recognition_with_an_object_now_held_leaves_its_disk_out() -> None:
    """A world may send the same recognition object with another holding: the object now held is not an
    obstacle any more, whatever was parsed before."""
    scenario = load_scenario("rearrangement")
    world = BuiltinWorld(scenario)
    world.reset(0)
    world.pose = np.array([*(world.true_positions[0] + [0.0, -0.8]), math.pi / 2])  # below m1, facing it
    observation = world.step(Command(), 0.0)
    movable = [seen.name for seen in observation.recognised if seen.kind.value == "movable"]
    assert movable, "the scan sees an object"
    memory = SensedMap(scenario.workspace)
    before = memory.observe(observation)
    after = memory.observe(dataclasses.replace(observation, holding=movable[0]))
    assert len(after.movable_radii) == len(before.movable_radii) - 1
