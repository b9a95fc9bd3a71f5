"""The trace recorder's clearance check against an exhaustive shapely check of every sample.

The recorder skips shapely for an obstacle when the 1-Lipschitz bound ``v₀ − ‖c − c₀‖`` already clears
the kept minimum (rip_opt.sim.trace).  The reference below asks shapely for every body, obstacle and
sample, with no bound: the per-name minima must be equal to the last bit and the collision (first
sample, first body, first obstacle in the documented order) the same.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from rip_opt.reactive.gripping import held_object_center
from rip_opt.sim.trace import COLLISION_TOLERANCE, TraceRecorder
from rip_opt.world import load_scenario


def _exhaustive(scenario, samples):
    """Minima per name and the first collision, every clearance from shapely directly."""
    outline = scenario.workspace.boundary_geometry
    names = [o.name for o in scenario.all_obstacles]
    geoms = [o.geometry for o in scenario.all_obstacles]
    object_names = scenario.object_names
    radii = [o.radius for o in scenario.objects]
    minima: dict[str, float] = {}
    first = None
    for time, pose, holding, positions in samples:
        bodies = [("robot", np.asarray(pose[:2], dtype=float), scenario.robot.radius)]
        if holding is not None:
            bodies.append((object_names[holding], positions[holding], radii[holding]))
        for body, center, radius in bodies:
            p = shapely.Point(center)
            wall = float(shapely.distance(p, outline.exterior))
            values = [("boundary", (wall if outline.contains(p) else -wall) - radius)]
            for name, g in zip(names, geoms, strict=True):
                d = float(shapely.distance(g, p))
                if d == 0:
                    d = -float(shapely.distance(g.boundary, p))
                values.append((name, d - radius))
            for j, name in enumerate(object_names):
                if j != holding:
                    values.append((name, math.hypot(*(positions[j] - center)) - radii[j] - radius))
            for name, value in values:
                minima[name] = min(minima.get(name, math.inf), value)
                if value < -COLLISION_TOLERANCE and first is None:
                    first = (time, body, name, value)
    return minima, first


def _walk(scenario, seed: int, n: int):
    """A random walk of the robot (steps of a control period, sometimes a jump), grasping and putting
    down objects on the way, passing through obstacles and outside the boundary at times."""
    rng = np.random.default_rng(seed)
    r = scenario.robot.radius
    radii = np.array([o.radius for o in scenario.objects])
    positions = np.array([o.true_position for o in scenario.objects], dtype=float)
    pose = np.array(scenario.robot.start_pose, dtype=float)
    holding = None
    samples = []
    for k in range(n):
        if rng.random() < 0.01:
            pose[:2] = rng.uniform(-0.5, 10.5, 2)  # a jump: the bound must not carry over
        else:
            pose[2] += rng.normal(0.0, 0.3)
            pose[:2] += 0.025 * np.array([math.cos(pose[2]), math.sin(pose[2])])
        if rng.random() < 0.01:
            holding = int(rng.integers(len(radii))) if holding is None else None
        if holding is not None:
            positions[holding] = held_object_center(pose, r, float(radii[holding]))
        samples.append((0.05 * k, pose.copy(), holding, positions.copy()))
    return samples


@pytest.mark.parametrize("name,seed", [("rearrangement", 0), ("rearrangement", 1), ("front", 2), ("warehouse", 3)])
def test_recorded_minima_and_collision_equal_the_exhaustive_check(name: str, seed: int) -> None:
    scenario = load_scenario(name)
    samples = _walk(scenario, seed, 1500)
    recorder = TraceRecorder(scenario.object_names, np.array([o.radius for o in scenario.objects]),
                             scenario.robot.radius, scenario.workspace.boundary_geometry,
                             [o.name for o in scenario.all_obstacles], [o.geometry for o in scenario.all_obstacles])
    for time, pose, holding, positions in samples:
        recorder.record(time, pose, holding, positions)
    minima, first = _exhaustive(scenario, samples)
    assert recorder.min_clearance == minima  # exact, not approximate
    if first is None:
        assert recorder.collision is None
    else:
        c = recorder.collision
        assert c is not None and (c.time, c.body, c.obstacle, c.clearance) == first


def test_the_bound_saves_shapely_calls_on_a_smooth_walk(monkeypatch: pytest.MonkeyPatch) -> None:
    # the point of the bound: far obstacles are not asked at every sample (yet every sample is checked,
    # as the test above shows)
    import rip_opt.sim.trace as trace

    scenario = load_scenario("rearrangement")
    calls = {"n": 0}
    real = trace.obstacle_clearances

    def counted(point, radius, geoms):
        calls["n"] += len(geoms)
        return real(point, radius, geoms)

    monkeypatch.setattr(trace, "obstacle_clearances", counted)
    recorder = TraceRecorder(scenario.object_names, np.array([o.radius for o in scenario.objects]),
                             scenario.robot.radius, scenario.workspace.boundary_geometry,
                             [o.name for o in scenario.all_obstacles], [o.geometry for o in scenario.all_obstacles])
    samples = [s for s in _walk(scenario, 5, 2000) if s[2] is None][:1000]
    for time, pose, _holding, positions in samples:
        recorder.record(time, pose, None, positions)
    assert calls["n"] < 0.5 * len(samples) * len(scenario.all_obstacles)
