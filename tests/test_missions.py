"""End-to-end missions on the paper's scenarios (issue 7): outcomes, replanning, Fix mode, safety, honesty.

Each scenario runs on two seeds; results are computed once per module.  The checks are properties of
the simulated truth, not of the code's own earlier output: clearance measured exactly against the true
geometry, the true object inside the online 3-σ ellipse at grasp time, the named replanning condition
firing, the task's actions all done.
"""

from __future__ import annotations

import numpy as np
import pytest

from rip_opt.sim import MissionResult, run_mission
from rip_opt.world import load_scenario

SEEDS = (0, 1)
SUCCESSFUL = ("front", "rearrangement", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint",
              "success_large_range")
CONDITION = {"replan_occluded": "uncertainty", "replan_mean_shift": "mean_shift",
             "replan_invalid_waypoint": "invalid_waypoint"}

_CACHE: dict[tuple[str, int], MissionResult] = {}


def mission(name: str, seed: int) -> MissionResult:
    key = (name, seed)
    if key not in _CACHE:
        _CACHE[key] = run_mission(name, seed=seed)
    return _CACHE[key]


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", SUCCESSFUL)
def test_scenario_succeeds_safely(name: str, seed: int) -> None:
    result = mission(name, seed)
    assert result.success, result.summary()
    assert result.min_clearance, "clearance was never measured"
    assert result.min_clearance_overall >= 0.0, result.summary()
    scenario = load_scenario(name)
    # Every released object ends inside the region the task names for it.
    for action in result.actions:
        if action.kind == "release" and action.success:
            j = scenario.object_names.index(action.object)
            final = result.trace.object_positions[-1, j]
            region = scenario.workspace.region(action.region)
            assert region.geometry.buffer(0.05).contains(_point(final)), (action, final)


def _point(xy: np.ndarray) -> object:
    from shapely.geometry import Point

    return Point(float(xy[0]), float(xy[1]))


@pytest.mark.parametrize("seed", SEEDS)
def test_rearrangement_uses_fix_mode_and_rotates_the_objects(seed: int) -> None:
    result = mission("rearrangement", seed)
    assert any(a.fix for a in result.actions) and result.fixes, result.summary()
    scenario = load_scenario("rearrangement")
    start = {o.name: np.array(o.true_position) for o in scenario.objects}
    final = dict(zip(scenario.object_names, result.trace.object_positions[-1], strict=True))
    for obj, goes_to in (("m1", "m2"), ("m2", "m3"), ("m3", "m1")):
        assert np.linalg.norm(final[obj] - start[goes_to]) < 0.6, (obj, final[obj], start[goes_to])


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", sorted(CONDITION))
def test_named_replanning_condition_fires(name: str, seed: int) -> None:
    result = mission(name, seed)
    fired = {event.condition for event in result.replans}
    assert CONDITION[name] in fired, (fired, result.summary())


@pytest.mark.parametrize("seed", SEEDS)
def test_small_range_fails_with_a_reason_and_large_range_succeeds(seed: int) -> None:
    small = mission("failure_small_range", seed)
    assert not small.success
    assert small.status == "infeasible"
    assert "grasp(m1)" in small.reason and "m1" in small.reason
    assert small.min_clearance_overall >= 0.0
    assert mission("success_large_range", seed).success


def test_online_belief_is_honest_at_every_grasp() -> None:
    grasps = [a for r in _all_results() for a in r.actions if a.kind == "grasp" and a.success]
    assert grasps
    assert all(a.truth_in_3sigma for a in grasps), [(a.atom, a.det_at_grasp) for a in grasps]
    eps = load_scenario("front").planner.epsilon
    assert all(a.det_at_grasp is not None and a.det_at_grasp <= eps for a in grasps)


def _all_results() -> list[MissionResult]:
    return [mission(name, seed) for name in (*SUCCESSFUL, "failure_small_range") for seed in SEEDS]


@pytest.mark.parametrize(
    ("task", "status", "fragment"),
    [
        ("F(grasp(m9) & F release(m9, l1))", "invalid_task", "m9"),
        ("F(grasp(m1) & release(m1, l1))", "infeasible", "cannot be"),
        ("F(grasp(m1) & F release(m1, l7))", "invalid_task", "l7"),
        ("F(grasp(m1) & X release(m1, l1))", "invalid_task", "X"),
        ("F(grasp(m1) &", "invalid_task", "column"),
    ],
)
def test_bad_tasks_end_with_a_reason(task: str, status: str, fragment: str) -> None:
    result = run_mission("front", seed=0, task=task)
    assert not result.success
    assert result.status == status, result.reason
    assert fragment in result.reason


def test_unreachable_region_ends_with_a_reason(tmp_path) -> None:
    from importlib import resources

    text = resources.files("rip_opt.world.scenarios").joinpath("front.toml").read_text()
    # The region sits in a slot 0.6 m wide between the wall and a known obstacle: the combined disk of
    # robot and object (diameter 0.9 m) can never get there.
    text = text.replace("vertices = [[0.6, 6.0], [1.8, 6.0], [1.8, 7.2], [0.6, 7.2]]",
                        "vertices = [[0.1, 6.0], [0.5, 6.0], [0.5, 7.0], [0.1, 7.0]]")
    text += """
[[workspace.obstacles]]
name = "partition"
vertices = [[0.6, 5.0], [1.0, 5.0], [1.0, 7.9], [0.6, 7.9]]
"""
    path = tmp_path / "slot.toml"
    path.write_text(text)
    result = run_mission(str(path), seed=0, time_limit=300.0)
    assert not result.success
    assert result.status in {"infeasible", "timeout"}, result.reason
    assert "release(m1, l1)" in result.reason or "time" in result.reason


def test_bad_overrides_are_reported_not_raised() -> None:
    result = run_mission("front", seed=0, planner={"p_v": 2.0})
    assert not result.success and "p_v" in result.reason
    result = run_mission("no_such_scenario", seed=0)
    assert result.status == "invalid_scenario" and "no_such_scenario" in result.reason
