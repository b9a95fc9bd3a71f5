"""The one check of a built-in scenario in IR-SIM, shared by test_irsim_scenarios_a.py and _b.py (two files
only so the suite's two workers share the missions)."""

from __future__ import annotations

import json
from pathlib import Path

from rip_opt.sim import run_mission
from rip_opt.sim.audit import task_accepts, trace_clearance
from rip_opt.world import load_scenario

RECORDED = json.loads((Path(__file__).resolve().parents[1] / "data" / "mission_action_logs.json").read_text("utf-8"))
#: How the built-in world ends the scenarios the recording does not hold, as the built-in world's own tests
#: assert it (indoor_flat: tests/sim/test_carry_through_doors.py, seeds 0-2 succeed), so they are not run twice.
BUILTIN_STATUS = {"indoor_flat": "success"}


def check_scenario_in_irsim(name: str, seed: int) -> None:
    """The scenario ends in IR-SIM as in the built-in world (its recorded status, else a built-in run), with no
    collision flag, a shapely clearance ≥ 0 from IR-SIM's poses, and a success the LTL semantics accept."""
    scenario = load_scenario(name)
    key = f"{name}/{seed}"
    if key in RECORDED["runs"]:
        builtin = RECORDED["runs"][key]["status"]
    elif name in BUILTIN_STATUS:
        builtin = BUILTIN_STATUS[name]
    else:
        builtin = run_mission(name, seed=seed).status
    result = run_mission(name, seed=seed, world="irsim")
    assert result.world == "irsim"
    assert result.status == builtin, result.summary()
    assert result.collision is None
    assert trace_clearance(scenario, result) >= -1e-9
    if result.success:
        assert task_accepts(result.task, result.letters)
    if name == "failure_small_range":
        assert "not localised" in result.reason or "no informative path" in result.reason
