"""The hard families of the soundness study load for every seed and are what they claim (issue 25)."""

from __future__ import annotations

import math

import pytest
from shapely.geometry import Point

from rip_opt.sweep.hard_worlds import HARD_FAMILIES, TASK, hard_mission


@pytest.mark.parametrize("family", HARD_FAMILIES)
@pytest.mark.parametrize("seed", range(6))
def test_every_seed_gives_a_valid_scenario_with_the_feasible_task(family: str, seed: int) -> None:
    scenario = hard_mission(family, seed)  # the loader's checks ran
    assert scenario.task == TASK
    if family in ("doorway", "corridor"):
        # m2 lies in the only gap between the two rooms: the wall pieces and m2's disk close it
        south, north = scenario.workspace.obstacles
        gap = north.geometry.bounds[1] - south.geometry.bounds[3]
        m2 = scenario.objects[1]
        below = m2.true_position[1] - m2.radius - south.geometry.bounds[3]
        above = north.geometry.bounds[1] - m2.true_position[1] - m2.radius
        assert max(below, above) < 2 * scenario.planning_radius < gap  # the disk passes only without m2
        assert south.geometry.bounds[3] < m2.true_position[1] < north.geometry.bounds[1]
    if family == "tiny_region":
        side = math.sqrt(scenario.workspace.regions[0].geometry.area)
        assert 2 * scenario.objects[0].radius < side <= 2 * scenario.objects[0].radius + 0.1 + 1e-9
    if family == "near_limits":
        x0, y0, x1, y1 = scenario.workspace.bounds
        crossing = math.hypot(x1 - x0, y1 - y0) / scenario.robot.v_max
        assert 0.35 * scenario.mission.time_limit < crossing < 0.75 * scenario.mission.time_limit
    region = scenario.workspace.regions[0].geometry
    assert not region.covers(Point(*scenario.objects[0].true_position))
