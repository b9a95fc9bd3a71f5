"""The autonomy in IR-SIM, a simulator nobody here wrote (rip_opt.sim.irsim_world).

What differs between IR-SIM and the built-in world, measured here rather than hidden by tolerances:

* **Integration.** IR-SIM's differential drive is forward Euler, ``x⁺ = x + v dt cos ψ``, ``ψ⁺ = ψ + ω dt``;
  the built-in world integrates the exact arc.  Per period the two differ by at most ``|v ω| dt² / 2``
  (the chord against the first-order step): 0.5 mm at ``v = 0.5 m/s``, ``ω = 0.8 rad/s``, ``dt = 0.05 s``.
  The reactive controller closes the loop on the pose it observes, so the missions end alike; their times
  and paths differ by a few per cent.
* **Lidar.** IR-SIM casts its beams against its own geometry — circles are inscribed 64-gons, so a beam may
  end up to ``r (1 − cos(π/64)) ≈ 0.0012 r`` beyond the true circle — and its wall outline is an obstacle
  the built-in sensor does not see; its beams are symmetric about the heading.  Polygons are the same shapes,
  so beams that hit them agree to rounding.

Every mission here is judged by IR-SIM's collision flags and by the clearance recomputed with shapely from
the poses IR-SIM reports (:func:`rip_opt.sim.audit.trace_clearance`), and a success must be accepted by the
independent LTL semantics of the executed word.
"""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

pytest.importorskip("irsim")

from rip_opt.agent import Command
from rip_opt.reactive import integrate_unicycle
from rip_opt.reactive.range_sensor import RangeSensor
from rip_opt.sim import apply_overrides, run_mission
from rip_opt.sim.audit import is_false_success, trace_clearance
from rip_opt.sim.irsim_world import IrSimWorld
from rip_opt.sweep.random_tasks import soundness_mission
from rip_opt.world import load_scenario


def test_import_leaves_the_figures_backend_alone() -> None:
    before = matplotlib.get_backend()
    IrSimWorld(load_scenario("front"))
    assert matplotlib.get_backend() == before


def test_irsim_integrates_by_euler_within_the_bound_of_the_exact_arc() -> None:
    scenario = load_scenario("front")
    world = IrSimWorld(scenario)
    obs = world.reset(0)
    v, omega, dt = 0.5, 0.8, scenario.mission.dt
    exact = obs.pose.copy()
    for _ in range(100):
        before = obs.pose.copy()
        obs = world.step(Command(v, omega, dt), dt)
        euler = np.array([before[0] + v * dt * math.cos(before[2]), before[1] + v * dt * math.sin(before[2])])
        np.testing.assert_allclose(obs.pose[:2], euler, atol=1e-12)  # IR-SIM's own step, exactly
        arc = integrate_unicycle(before, (v, omega), dt)
        assert float(np.linalg.norm(arc[:2] - obs.pose[:2])) <= abs(v * omega) * dt * dt / 2 + 1e-12
        exact = integrate_unicycle(exact, (v, omega), dt)
    drift = float(np.linalg.norm(exact[:2] - obs.pose[:2]))
    assert 0.005 < drift < 0.05  # about 2 cm after 100 periods: the worlds differ, and by this much
    world.close()


def test_irsim_ranges_agree_with_the_builtin_sensor_on_polygons() -> None:
    scenario = apply_overrides(load_scenario("front"), {"robot": {"start_pose": (5.0, 3.6, 1.2)}})  # below the wall
    world = IrSimWorld(scenario)
    obs = world.step(Command(), 0.0) if world.reset(0) else None
    assert obs is not None
    polygons = [o for o in scenario.workspace.obstacles]
    sensor = RangeSensor([o.geometry for o in polygons])
    scan = obs.scan
    assert scan is not None
    offsets = scan.angles - obs.pose[2]
    ours = []
    for angle in offsets:
        ray = sensor.scan(np.array([obs.pose[0], obs.pose[1], obs.pose[2] + angle]), 1, scan.max_range)
        ours.append((ray.ranges[0], ray.hit_index[0]))
    hit_polygon = [k for k, h in enumerate(scan.hit) if h >= 0 and obs.recognised[h].name in {o.name for o in polygons}]
    assert hit_polygon, "the drive should bring a known polygon in view"
    for k in hit_polygon:
        assert ours[k][0] == pytest.approx(scan.ranges[k], abs=1e-9)
    world.close()


@pytest.mark.slow
@pytest.mark.parametrize(("family", "seed"), [("front", 3), ("replan_occluded", 4), ("rearrangement", 5),
                                              ("replan_mean_shift", 6)])
def test_random_missions_in_irsim_claim_no_false_success_and_never_collide(family: str, seed: int) -> None:
    mission = soundness_mission(family, seed)
    result = run_mission(mission.scenario, seed=seed, world="irsim")
    assert result.collision is None, result.summary()
    assert trace_clearance(mission.scenario, result) >= -1e-9
    assert not is_false_success(mission.scenario, result)
    if not result.success:
        assert result.reason
