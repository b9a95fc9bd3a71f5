"""A target region that an unmapped obstacle covers: the release fails naming the region, not the stall."""

from __future__ import annotations

from pathlib import Path

import rip_opt
from rip_opt.sim.audit import trace_clearance

WORLD = """
name = "covered_bin"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]
[[unknown_obstacles]]
name = "crate"
type = "polygon"
vertices = [[6.2, 0.2], [7.8, 0.2], [7.8, 1.8], [6.2, 1.8]]
[[regions]]
name = "bin"
vertices = [[6.3, 0.3], [7.7, 0.3], [7.7, 1.7], [6.3, 1.7]]
[[objects]]
name = "b"
radius = 0.15
position = [2.0, 1.5]
prior_mean = [2.2, 1.3]
prior_cov = [[0.1, 0.0], [0.0, 0.1]]
[robot]
start = [1.0, 1.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "F(grasp(b) & F release(b, bin))"
"""


def test_a_bin_covered_by_an_unmapped_crate_is_named(tmp_path: Path) -> None:
    path = tmp_path / "covered.toml"
    path.write_text(WORLD)
    scenario = rip_opt.load_scenario(path)
    result = rip_opt.run_mission(scenario, seed=0)
    assert result.status == "infeasible", result.summary()
    assert "no free spot in bin fits b with what was sensed" in result.reason, result.reason
    assert frozenset({"grasp(b)"}) in result.letters and not any("release" in a for x in result.letters for a in x)
    assert trace_clearance(scenario, result) >= 0.0
