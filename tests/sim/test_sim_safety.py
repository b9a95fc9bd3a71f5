"""A result never lies about safety (issue 14 points 1, 2-reporting and 6).

References: the step bound is checked against its closed form; collisions are provoked with a stub
controller that drives straight into the wall (the time and place follow from the kinematics); the
reported clearance is recomputed from the trace alone with shapely (:func:`rip_opt.sim.audit
.trace_clearance`, start pose and carried object included) on seeded random missions.
"""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace

import numpy as np
import pytest
import shapely

from rip_opt.errors import ParameterError
from rip_opt.params.mission import DT_FRACTION, MissionParams, check_step_bound
from rip_opt.sim import MissionRunner, MissionStatus, run_mission
from rip_opt.sim.audit import trace_clearance
from rip_opt.sweep.random_scenarios import random_scenario
from rip_opt.world import load_scenario


def test_step_bound_is_the_documented_fraction_of_radius_over_speed() -> None:
    bound = DT_FRACTION * 0.25 / 0.5
    check_step_bound(MissionParams(dt=bound), 0.25, 0.5)
    with pytest.raises(ParameterError, match="dt"):
        check_step_bound(MissionParams(dt=bound * 1.01), 0.25, 0.5)


@pytest.mark.parametrize("dt", [1.0, 5.0])
def test_a_large_step_is_rejected_not_run(dt: float) -> None:
    """Issue 14 point 1: dt = 1 s used to end 'success' with the carried object 0.225 m inside the wall."""
    result = run_mission("front", seed=0, mission={"dt": dt})
    assert not result.success
    assert result.status == MissionStatus.INVALID_SCENARIO
    assert "dt" in result.reason and "radius / v_max" in result.reason


def test_a_tiny_step_is_rejected_not_run() -> None:
    result = run_mission("front", seed=0, mission={"dt": 1e-9})
    assert not result.success and "time_limit / dt" in result.reason


def _stub(command: tuple[float, float], braked: bool = False) -> Callable[..., SimpleNamespace]:
    def step(*args: object, **kwargs: object) -> SimpleNamespace:
        return SimpleNamespace(waypoint_index=0, filter_active=False, braked=braked, arrived=False,
                               command=np.array(command, dtype=float),
                               filter_status="solver_failed" if braked else "ok")
    return step


def test_driving_into_the_wall_is_a_collision_with_where_and_when() -> None:
    scenario = load_scenario("front")
    runner = MissionRunner(scenario, seed=0)
    runner.agent.controller.step = _stub((scenario.robot.v_max, 0.0))  # type: ignore[method-assign,assignment]
    result = runner.run()
    assert not result.success
    assert result.status == MissionStatus.COLLISION, result.summary()
    hit = result.collision
    assert hit is not None and hit.body == "robot" and hit.obstacle == "boundary"
    # Start (1, 1) heading +x at v_max: the disk of radius r touches x = 10 after (10 − r − 1) / v_max s.
    touch = (10.0 - scenario.robot.radius - 1.0) / scenario.robot.v_max
    assert touch < hit.time <= touch + 2 * scenario.mission.dt
    assert hit.position[0] > 10.0 - scenario.robot.radius
    assert result.min_clearance["boundary"] < 0
    assert "collision" in result.reason


def test_braking_is_recorded() -> None:
    scenario = load_scenario("front")
    runner = MissionRunner(scenario, seed=0, params=MissionParams(time_limit=30.0))
    runner.agent.controller.step = _stub((0.0, 0.0), braked=True)  # type: ignore[method-assign,assignment]
    result = runner.run()
    assert not result.success
    assert len(result.brakes) == result.filter_failures > 0
    assert all(b.filter_status == "solver_failed" for b in result.brakes)


def test_reported_clearance_includes_the_start_pose() -> None:
    """Issue 14 point 6: a robot that starts closer to the wall than it ever gets again."""
    scenario = load_scenario("front")
    result = run_mission("front", seed=0, robot={"start_pose": (0.3, 1.0, 0.0)}, time_limit=30.0)
    start = shapely.points(np.array([[0.3, 1.0]]))
    at_start = float(shapely.distance(scenario.workspace.boundary_geometry.exterior, start)[0]) - scenario.robot.radius
    assert result.min_clearance["boundary"] <= at_start + 1e-12, result.summary()


MC_FAMILIES = ("front", "replan_occluded", "replan_mean_shift", "rearrangement")


QUICK_MC = (("front", 0), ("replan_occluded", 1))


@pytest.mark.parametrize(("family", "seed"), [
    *QUICK_MC, *(pytest.param(f, s, marks=pytest.mark.slow) for f in MC_FAMILIES for s in (0, 1)
                 if (f, s) not in QUICK_MC)])
def test_monte_carlo_clearance_matches_the_trace(family: str, seed: int) -> None:
    """Quick Monte Carlo: the reported minimum equals the shapely recomputation from the trace, with the
    carried object, and a run that is not a collision never has negative clearance."""
    scenario = random_scenario(family, seed)
    result = run_mission(scenario, seed=seed, time_limit=70.0, planner={"time_budget": 1000.0})
    reference = trace_clearance(scenario, result)
    assert result.min_clearance_overall == pytest.approx(reference, abs=1e-6), result.summary()
    if result.status != MissionStatus.COLLISION:
        assert reference >= 0.0, result.summary()
    if result.success:
        assert result.collision is None
