"""A team in IR-SIM (rip_opt.sim.irsim_team_world): the robots share one IR-SIM environment.

References: the same soundness check as the built-in team world (``test_team_runtime.check_team_success``:
the independent lasso semantics on the team's word, clearances recomputed with shapely); IR-SIM's own
collision flags count as collisions.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

pytest.importorskip("irsim")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_team_runtime import _room, check_team_success

from rip_opt import run_mission


@pytest.mark.slow
def test_a_team_runs_in_irsim_and_its_success_is_sound() -> None:
    scenario = _room("F(grasp(m1)@r2 & F release(m1, A))", name="irsim_team")
    result = run_mission(scenario, seed=0, world="irsim")
    assert result.world == "irsim"
    check_team_success(scenario, result)
    assert {a.atom for a in result.actions} == {"grasp(m1)@r2", "release(m1, A)@r2"}
    assert all(m.world == "irsim" for m in result.members)
