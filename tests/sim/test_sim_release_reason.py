"""A target region that an unmapped obstacle covers: the release fails naming the region, not the stall."""

from __future__ import annotations

from test_release_regressions import scenario

import rip_opt
from rip_opt.sim.audit import trace_clearance

COVERED_BIN = '[[regions]]\nname = "bin"\nvertices = [[3.3, 4.6], [4.7, 4.6], [4.7, 5.8], [3.3, 5.8]]\n'
CRATE = ('[[unknown_obstacles]]\nname = "crate"\ntype = "polygon"\n'
         'vertices = [[3.2, 4.5], [4.8, 4.5], [4.8, 5.9], [3.2, 5.9]]\n')


def test_a_bin_covered_by_an_unmapped_crate_is_named() -> None:
    sc = scenario("covered_bin", "F(grasp(m1) & F release(m1, bin))", extra=CRATE, regions=COVERED_BIN)
    result = rip_opt.run_mission(sc, seed=0)
    assert result.status == "infeasible", result.summary()
    assert "no free spot in bin fits m1 with what was sensed" in result.reason, result.reason
    assert frozenset({"grasp(m1)"}) in result.letters and not any("release" in a for x in result.letters for a in x)
    assert trace_clearance(sc, result) >= 0.0
