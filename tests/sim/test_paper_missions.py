"""End-to-end missions on the paper's scenarios (issue 7): outcomes, replanning, Fix mode, safety, honesty.

Each scenario runs on two seeds; results are computed once per module (with the recording's overrides, so
the same 14 runs are also checked against the recorded action logs of tests/sim/recorded_runs.py).  The
checks are properties of the simulated truth, not of the code's own earlier output: clearance measured
exactly against the true geometry, the true object inside the online 3-σ ellipse at grasp time, the named
replanning condition firing, the task's actions all done.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from recorded_runs import RECORDED, check_recorded
from test_symbolic_oracle import holds

from rip_opt.informative.plan import PlanStatus
from rip_opt.sim import MissionResult, run_mission
from rip_opt.sim.audit import word_from_trace
from rip_opt.symbolic.parser import parse_ltl
from rip_opt.world import load_scenario

SEEDS = (0, 1)
SUCCESSFUL = ("front", "rearrangement", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint",
              "success_large_range")
CONDITION = {"replan_occluded": "uncertainty", "replan_mean_shift": "mean_shift",
             "replan_invalid_waypoint": "invalid_waypoint"}

@pytest.fixture(scope="module")
def missions() -> dict[tuple[str, int], MissionResult]:
    """Every scenario × seed run once for the module, on two worker processes (the machine's cores)."""
    from joblib import Parallel, delayed

    keys = [(name, seed) for name in (*SUCCESSFUL, "failure_small_range") for seed in SEEDS]
    # with the recording's overrides (wall-clock limits lifted), so the same runs are the regression guard too
    results = Parallel(n_jobs=2)(delayed(run_mission)(name, seed=seed, **RECORDED["overrides"])
                                 for name, seed in keys)
    return dict(zip(keys, results, strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(RECORDED["runs"]))
def test_action_log_matches_the_recorded_run(key: str, missions: dict[tuple[str, int], MissionResult]) -> None:
    """The refactoring guard (tests/sim/recorded_runs.py): each of the 14 runs gives its recorded action log."""
    name, seed = key.rsplit("/", 1)
    check_recorded(key, missions[(name, int(seed))])


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", (*SUCCESSFUL, "failure_small_range"))
def test_the_trace_alone_rebuilds_the_reported_word(missions: dict, name: str, seed: int) -> None:
    """Gripper transitions and put-downs inside regions, read off the trace's true positions, write the
    word the robot reports: the trace ends in the state the word claims (also after a failed action)."""
    result = missions[(name, seed)]
    assert word_from_trace(load_scenario(name), result) == result.letters, result.summary()


def trace_clearance(name: str, result: MissionResult) -> float:
    """Reference clearance from the trace alone: every sampled robot disk (and held object disk) against
    the true obstacles, the boundary and the objects not held, with plain shapely distances."""
    scenario = load_scenario(name)
    trace = result.trace
    r = scenario.robot.radius
    radii = np.array([o.radius for o in scenario.objects])
    outline = scenario.workspace.boundary_geometry
    geoms = [o.geometry for o in scenario.all_obstacles]
    worst = np.inf
    bodies = [(trace.poses[:, :2], np.full(len(trace.times), r))]
    held = trace.holding >= 0
    if np.any(held):
        rows = np.flatnonzero(held)
        bodies.append((trace.object_positions[rows, trace.holding[rows]], radii[trace.holding[rows]]))
    for centers, body in bodies:
        pts = shapely.points(centers)
        inside = shapely.contains(outline, pts)
        worst = min(worst, float(np.min(np.where(inside, shapely.distance(outline.exterior, pts), -1.0) - body)))
        for g in geoms:
            worst = min(worst, float(np.min(shapely.distance(g, pts) - body)))
    for j in range(len(scenario.objects)):
        free = trace.holding != j
        gap = np.linalg.norm(trace.poses[free, :2] - trace.object_positions[free, j], axis=1) - r - radii[j]
        worst = min(worst, float(gap.min()))
        carried = free & held
        if np.any(carried):
            rows = np.flatnonzero(carried)
            held_centers = trace.object_positions[rows, trace.holding[rows]]
            gap = np.linalg.norm(held_centers - trace.object_positions[rows, j], axis=1)
            worst = min(worst, float(np.min(gap - radii[trace.holding[rows]] - radii[j])))
    return worst


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", SUCCESSFUL)
def test_scenario_succeeds_safely(missions: dict, name: str, seed: int) -> None:
    result = missions[(name, seed)]
    assert result.success, result.summary()
    assert trace_clearance(name, result) >= 0.0, result.summary()
    assert result.min_clearance_overall == pytest.approx(trace_clearance(name, result), abs=0.02)
    scenario = load_scenario(name)
    # Success is checked on the executed word (Fix steps included) by the lasso semantics.
    assert holds(parse_ltl(scenario.task), list(result.letters), [frozenset()]), result.summary()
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


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_rearrangement_uses_fix_mode_and_rotates_the_objects(missions: dict, seed: int) -> None:
    result = missions[("rearrangement", seed)]
    assert any(a.fix for a in result.actions) and result.fixes, result.summary()
    scenario = load_scenario("rearrangement")
    start = {o.name: np.array(o.true_position) for o in scenario.objects}
    final = dict(zip(scenario.object_names, result.trace.object_positions[-1], strict=True))
    for obj, goes_to in (("m1", "m2"), ("m2", "m3"), ("m3", "m1")):
        assert np.linalg.norm(final[obj] - start[goes_to]) < 0.6, (obj, final[obj], start[goes_to])


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", sorted(CONDITION))
def test_named_replanning_condition_fires(missions: dict, name: str, seed: int) -> None:
    result = missions[(name, seed)]
    fired = {event.condition for event in result.replans}
    assert CONDITION[name] in fired, (fired, result.summary())


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_small_range_fails_with_a_reason_and_large_range_succeeds(missions: dict, seed: int) -> None:
    small = missions[("failure_small_range", seed)]
    assert not small.success
    assert small.status == "infeasible"
    assert "grasp(m1)" in small.reason and "m1" in small.reason
    # the paper's reason, in words: the certified bound says no path can localise m1
    assert PlanStatus.NOT_LOCALISABLE.explanation in small.reason
    # ... and what that verdict rests on: the range shortened because m1 was not seen where expected
    assert "the prior may be wrong" in small.reason and "sensing range assumed" in small.reason
    assert trace_clearance("failure_small_range", small) >= 0.0
    assert missions[("success_large_range", seed)].success


@pytest.mark.slow
def test_online_belief_is_honest_at_every_grasp(missions: dict) -> None:
    """From the trace: at each grasp the true centre lies in the 3-σ ellipse of the belief the robot had."""
    eps = load_scenario("front").planner.epsilon
    checked = 0
    for (name, _), result in missions.items():
        trace = result.trace
        names = list(trace.object_names)
        for action in result.actions:
            if action.kind != "grasp" or not action.success:
                continue
            j = names.index(action.object)
            snaps = np.flatnonzero(trace.belief_times <= action.end_time + 1e-9)
            before = snaps[-2]  # the last snapshot is the collapse onto the gripper at the grasp itself
            mean = trace.belief_means[before, j]
            cov = trace.belief_covariances[before, 2 * j:2 * j + 2, 2 * j:2 * j + 2]
            # the first sample at the grasp's time: the state before the gripper closed (the sample after it,
            # at the same time, has the object in the gripper)
            at = np.flatnonzero(np.abs(trace.times - action.end_time) <= 1e-9)
            row = int(at[0]) if at.size else int(np.flatnonzero(trace.times <= action.end_time)[-1])
            err = trace.object_positions[row, j] - mean
            assert float(err @ np.linalg.solve(cov, err)) <= 9.0, (name, action.atom, err, cov)
            assert np.linalg.det(cov) <= eps, (name, action.atom)
            checked += 1
    assert checked >= len(missions) // 2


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


@pytest.mark.slow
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
    assert result.status == "infeasible", result.reason
    assert "release(m1, l1)" in result.reason


def test_bad_overrides_are_reported_not_raised() -> None:
    result = run_mission("front", seed=0, planner={"p_v": 2.0})
    assert not result.success and "p_v" in result.reason
    result = run_mission("no_such_scenario", seed=0)
    assert result.status == "invalid_scenario" and "no_such_scenario" in result.reason
