"""The built-in scenarios in IR-SIM end as in the built-in world: front, rearrangement and two replanning scenarios.

The other half is in test_irsim_scenarios_b.py, so the suite's two workers share the missions; see
tests/sim/test_irsim_world.py for what differs between the worlds and how every run is judged.
"""

from __future__ import annotations

import pytest

pytest.importorskip("irsim")

from irsim_scenario_check import check_scenario_in_irsim

SCENARIOS = ("front", "rearrangement", "replan_occluded", "replan_mean_shift")


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("seed", [0, 1])
def test_scenarios_end_in_irsim_as_in_the_builtin_world(name: str, seed: int) -> None:
    check_scenario_in_irsim(name, seed)
