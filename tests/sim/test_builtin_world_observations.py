"""Every observation of the built-in world against the geometry it claims, through whole missions.

The world keeps the last scan's recognised obstacles while the same geometries are hit (and the beams'
table into them); whatever it keeps, each observation must say what the beams really hit: a beam with a
recognised obstacle ends on that obstacle's boundary (the true polygon, or the object's true disk where
the object is now), a beam with none returns the maximum range, every recognised obstacle is hit by some
beam, and the object in the gripper is never among them.  Checked at every period of missions that grasp,
carry and release (so the hit objects, their disks and the set of objects a beam can hit all change).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from rip_opt.agent import Agent, Knowledge
from rip_opt.agent.messages import Observation, ObstacleKind
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.sim.loop import run_agent
from rip_opt.world import load_scenario
from rip_opt.world.shapes import CircleObstacle


class CheckingWorld(BuiltinWorld):
    """The built-in world, checking each observation it gives against its own truth."""

    checked = 0
    beams = 0

    def _observe(self, readings):  # type: ignore[no-untyped-def]
        observation = super()._observe(readings)
        self._check(observation)
        return observation

    def _check(self, observation: Observation) -> None:
        scan = observation.scan
        assert scan is not None
        recognised = observation.recognised
        assert len({r.id for r in recognised}) == len(recognised)
        assert set(scan.hit.tolist()) - {-1} == set(range(len(recognised)))  # each one hit by some beam
        np.testing.assert_array_equal(scan.ranges[scan.hit < 0], scan.max_range)
        ends = scan.end_points(observation.pose[:2])
        for k, entry in enumerate(recognised):
            assert entry.name != observation.holding
            points = ends[scan.hit == k]
            if entry.kind is ObstacleKind.MOVABLE:
                j = self.names.index(entry.name)
                assert isinstance(entry.shape, CircleObstacle)
                true = self.true_positions[j]
                assert math.dist(entry.shape.center, true) == 0.0 and entry.shape.radius == self.radii[j]
                gap = np.abs(np.hypot(*(points - true).T) - self.radii[j])
            else:
                assert entry.shape is not None
                gap = shapely.distance(entry.shape.geometry.boundary, shapely.points(points))
            assert float(np.max(gap)) <= 1e-6, (entry.name, float(np.max(gap)))
        self.checked += 1
        self.beams += int((scan.hit >= 0).sum())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["front", "rearrangement"])
def test_every_observation_says_what_its_beams_hit(name: str) -> None:
    scenario = load_scenario(name)
    world = CheckingWorld(scenario)
    result = run_agent(Agent(Knowledge.from_scenario(scenario), seed=0), world, 0, name, 0)
    assert result.success, result.summary()
    assert any(a.atom.startswith("grasp") for a in result.actions)
    assert world.checked > 1000 and world.beams > 10 * world.checked


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kept_entries_answer_like_a_fresh_world_on_a_random_walk(seed: int) -> None:
    """Small moves, jumps and changes of the held object in a world with many obstacles and objects: each
    observation of the world that keeps its entries equals a fresh world's (nothing kept) and passes the
    geometric check above."""
    from rip_opt.reactive.gripping import held_object_center

    scenario = load_scenario("warehouse")
    world = CheckingWorld(scenario)
    world.reset(seed)
    rng = np.random.default_rng(seed)
    lo, hi = np.array(scenario.workspace.boundary_geometry.bounds[:2]), np.array(
        scenario.workspace.boundary_geometry.bounds[2:])
    for k in range(400):
        if rng.random() < 0.05:
            world.pose = np.array([*rng.uniform(lo, hi), rng.uniform(-math.pi, math.pi)])
        else:
            world.pose = world.pose + np.array([*rng.normal(0.0, 0.05, 2), rng.normal(0.0, 0.3)])
        if rng.random() < 0.05:
            world.holding = None if world.holding is not None or rng.random() < 0.3 else int(
                rng.integers(len(world.names)))
        if world.holding is not None:
            world.true_positions[world.holding] = held_object_center(world.pose, world.robot.radius,
                                                                     float(world.radii[world.holding]))
        kept = world._observe(())
        fresh_world = CheckingWorld(scenario)
        fresh_world.pose, fresh_world.holding = world.pose.copy(), world.holding
        fresh_world.true_positions = world.true_positions.copy()
        fresh = fresh_world._observe(())
        assert [(r.id, r.name, r.kind, r.shape) for r in kept.recognised] == [
            (r.id, r.name, r.kind, r.shape) for r in fresh.recognised], k
        np.testing.assert_array_equal(kept.scan.hit, fresh.scan.hit)
        np.testing.assert_array_equal(kept.scan.ranges, fresh.scan.ranges)
