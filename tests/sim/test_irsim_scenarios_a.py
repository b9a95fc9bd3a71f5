"""The built-in scenarios in IR-SIM end as in the built-in world: front, rearrangement and two replanning scenarios.

The other half is in test_irsim_scenarios_b.py, so the suite's two workers share the missions; see
tests/sim/test_irsim_world.py for what differs between the worlds and how every run is judged.
"""

from __future__ import annotations

import pytest

pytest.importorskip("irsim")

from irsim_scenario_check import check_scenario_in_irsim
from long_tests import long_test

SCENARIOS = ("front", "rearrangement", "replan_occluded", "replan_mean_shift")


@pytest.mark.slow
#: rearrangement (about 20 s a seed in IR-SIM) runs its seed 1 with RIP_OPT_LONG_TESTS=1 only (suite time).
@pytest.mark.parametrize(("name", "seed"), [pytest.param(n, s, marks=long_test) if (n, s) == ("rearrangement", 1)
                                            else (n, s) for s in (0, 1) for n in SCENARIOS])
def test_scenarios_end_in_irsim_as_in_the_builtin_world(name: str, seed: int) -> None:
    check_scenario_in_irsim(name, seed)
