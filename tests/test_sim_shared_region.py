"""A release into a roomy region that already holds another object puts the new object beside it.

The earlier object must stay where it is: no Fix mode (the word has no grasp of the earlier object)
when a free spot of the region fits the held object.  Checked independently of the runner: the region
polygon is rebuilt here with shapely from the vertices the scenario text gives, the objects' final
centres come from the recorded trace, the word is judged by the audit's LTL acceptance and the trace
by the audit's true clearance.  A region that fits only one object still needs Fix mode (the earlier
object is moved out and the new one released in the region).
"""

from __future__ import annotations

import pytest
from shapely.geometry import Point, Polygon

from rip_opt.sim import run_mission
from rip_opt.sim.audit import task_accepts, trace_clearance
from rip_opt.sim.result import MissionResult, MissionStatus
from rip_opt.world.scenario import Scenario, loads_scenario

ROOMY = [(5.1, 4.1), (6.6, 4.1), (6.6, 5.6), (5.1, 5.6)]  # 1.5 m square, "cup" at its centre
TIGHT = [(5.55, 4.55), (6.15, 4.55), (6.15, 5.15), (5.55, 5.15)]  # 0.6 m square: one object only
TASK = "F(grasp(box) & F release(box, shelf))"

WORLD = """name = "shared shelf"
[workspace]
boundary = [[0.0, 0.0], [7.0, 0.0], [7.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "crate"
vertices = [[3.0, 2.2], [3.9, 2.2], [3.9, 3.1], [3.0, 3.1]]
[[regions]]
name = "shelf"
vertices = {vertices}
[[regions]]
name = "dock"
vertices = [[0.3, 4.4], [1.5, 4.4], [1.5, 5.6], [0.3, 5.6]]
[[objects]]
name = "box"
radius = 0.18
position = [5.8, 1.2]
prior_mean = [5.6, 1.4]
prior_cov = [[0.08, 0.0], [0.0, 0.08]]
[[objects]]
name = "cup"
radius = 0.15
position = [5.85, 4.85]
prior_mean = [5.85, 4.85]
prior_cov = [[0.01, 0.0], [0.0, 0.01]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "{task}"
[mission]
time_limit = 600.0
"""


def world(vertices: list[tuple[float, float]]) -> Scenario:
    text = "[" + ", ".join(f"[{x}, {y}]" for x, y in vertices) + "]"
    return loads_scenario(WORLD.format(vertices=text, task=TASK))


def final_centres(scenario: Scenario, result: MissionResult) -> dict[str, Point]:
    last = result.trace.object_positions[-1]
    return {o.name: Point(float(last[i][0]), float(last[i][1])) for i, o in enumerate(scenario.objects)}


def check_accepted(scenario: Scenario, result: MissionResult) -> None:
    assert result.status == MissionStatus.SUCCESS, result.summary()
    assert task_accepts(TASK, result.letters), result.summary()
    assert trace_clearance(scenario, result) >= 0.0, result.summary()


@pytest.mark.parametrize("seed", [0, 1])
def test_box_is_released_beside_the_cup_without_moving_it(seed: int) -> None:
    scenario = world(ROOMY)
    result = run_mission(scenario, seed=seed)
    check_accepted(scenario, result)
    letters = [sorted(letter) for letter in result.letters]
    assert ["grasp(cup)"] not in letters, result.summary()
    assert not result.fixes, result.summary()
    shelf = Polygon(ROOMY)
    centres = final_centres(scenario, result)
    assert shelf.covers(centres["cup"]) and shelf.covers(centres["box"]), centres
    # The cup was not touched: it ends exactly where it started.
    assert centres["cup"].distance(Point(5.85, 4.85)) < 1e-9, centres


def test_a_region_that_fits_one_object_still_needs_fix_mode() -> None:
    scenario = world(TIGHT)
    result = run_mission(scenario, seed=0)
    check_accepted(scenario, result)
    letters = [sorted(letter) for letter in result.letters]
    assert ["grasp(cup)"] in letters and result.fixes, result.summary()
    centres = final_centres(scenario, result)
    assert Polygon(TIGHT).covers(centres["box"]), centres
    assert not Polygon(TIGHT).covers(centres["cup"]), centres
