"""The big built-in world (issue 31): ``warehouse_large`` — 40 × 40 m, 102 known and unknown polygon and
circle obstacles, four aisles, ten objects — succeeds (seed 0 here; seed 1 as measured on its page), and its
size is what the page says."""

from __future__ import annotations

import pytest
from long_tests import long_test

from rip_opt.sim import run_mission
from rip_opt.world import load_scenario
from rip_opt.world.shapes import CircleObstacle, PolygonObstacle


def test_warehouse_large_is_big() -> None:
    scenario = load_scenario("warehouse_large")
    minx, miny, maxx, maxy = scenario.workspace.boundary_geometry.bounds
    assert (maxx - minx, maxy - miny) == (40.0, 40.0)
    unknown = scenario.unknown_obstacles
    assert len(scenario.workspace.obstacles) + len(unknown) >= 100
    assert any(isinstance(o, PolygonObstacle) and o.familiar for o in unknown)
    assert any(isinstance(o, CircleObstacle) for o in unknown)
    assert len(scenario.objects) >= 10


@pytest.mark.slow
@long_test
@pytest.mark.parametrize("seed", [0, 1])  # both succeed (docs/scenarios/warehouse_large.md)
def test_warehouse_large_succeeds(seed: int) -> None:
    result = run_mission("warehouse_large", seed=seed)
    assert result.success, result.reason
    assert len(result.word) >= 20
    assert result.latency is not None and result.latency.periods > 10_000
    assert any("informative planning" in p.what for p in result.pauses)
