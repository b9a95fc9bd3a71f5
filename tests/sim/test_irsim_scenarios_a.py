"""The built-in scenarios in IR-SIM end as in the built-in world: front, rearrangement and two replanning scenarios.

The other half is in test_irsim_scenarios_b.py, so the suite's two workers share the missions; see
tests/sim/test_irsim_world.py for what differs between the worlds and how every run is judged.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("irsim")

from rip_opt.sim import run_mission
from rip_opt.sim.audit import task_accepts, trace_clearance
from rip_opt.world import load_scenario

RECORDED = json.loads((Path(__file__).resolve().parents[1] / "data" / "mission_action_logs.json").read_text("utf-8"))
SCENARIOS = ("front", "rearrangement", "replan_occluded", "replan_mean_shift")


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("seed", [0, 1])
def test_scenarios_end_in_irsim_as_in_the_builtin_world(name: str, seed: int) -> None:
    scenario = load_scenario(name)
    key = f"{name}/{seed}"
    builtin = RECORDED["runs"][key]["status"] if key in RECORDED["runs"] else run_mission(name, seed=seed).status
    result = run_mission(name, seed=seed, world="irsim")
    assert result.world == "irsim"
    assert result.status == builtin, result.summary()
    assert result.collision is None
    assert trace_clearance(scenario, result) >= -1e-9
    if result.success:
        assert task_accepts(result.task, result.letters)
    if name == "failure_small_range":
        assert "not localised" in result.reason or "no informative path" in result.reason
