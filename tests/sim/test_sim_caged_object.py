"""A mission whose object the robot finds walled in by unknown obstacles: the failure says so.

The object stands inside four thin unknown walls (a cage) the map does not have.  The planner proves that no
path can localise it; the reason must name the sensed walls around its estimate, not only the assumptions
(the planning disk, a shortened sensing range) that had nothing to do with it.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from rip_opt.sim import run_mission

CAGE = """
name = "caged_object"
description = "m1 stands in a cage of four unknown thin walls."

[workspace]
boundary = [[0.0, 0.0], [7.0, 0.0], [7.0, 5.0], [0.0, 5.0]]

[[unknown_obstacles]]
name = "south"
type = "polygon"
vertices = [[3.0, 1.5], [4.2, 1.5], [4.2, 1.6], [3.0, 1.6]]

[[unknown_obstacles]]
name = "north"
type = "polygon"
vertices = [[3.0, 2.7], [4.2, 2.7], [4.2, 2.8], [3.0, 2.8]]

[[unknown_obstacles]]
name = "west"
type = "polygon"
vertices = [[3.0, 1.6], [3.1, 1.6], [3.1, 2.7], [3.0, 2.7]]

[[unknown_obstacles]]
name = "east"
type = "polygon"
vertices = [[4.1, 1.6], [4.2, 1.6], [4.2, 2.7], [4.1, 2.7]]

[[regions]]
name = "bin"
vertices = [[5.6, 3.6], [6.6, 3.6], [6.6, 4.6], [5.6, 4.6]]

[[objects]]
name = "m1"
radius = 0.2
position = [3.6, 2.15]
prior_mean = [3.8, 2.0]
prior_cov = [[0.2, 0.05], [0.05, 0.15]]

[robot]
start = [1.0, 4.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 2.0
sigma0 = 0.02
kappa = 0.05

[task]
ltl = "F(grasp(m1) & F release(m1, bin))"
"""


def test_a_caged_object_fails_naming_the_sensed_walls(tmp_path: Path) -> None:
    path = tmp_path / "caged.toml"
    path.write_text(textwrap.dedent(CAGE), encoding="utf-8")
    result = run_mission(path, seed=0)
    assert not result.success
    assert "m1" in result.reason
    # the walls the robot sensed round the estimate are named as what blocks it
    assert "sensed on the way" in result.reason
    assert sum(name in result.reason for name in ("south", "north", "west", "east")) >= 2, result.reason
    assert all(value >= 0.0 for value in result.min_clearance.values()), result.min_clearance
