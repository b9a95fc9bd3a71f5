"""Scenarios with a team (``[[robots]]``, ``team_size``): what loads, what is refused, the overrides.

Reference: docs/concepts/teams.md#scenarios (the rules are stated there; the messages name the entry).
"""

from __future__ import annotations

import pytest

from rip_opt.errors import ScenarioError
from rip_opt.sim.mission import apply_overrides
from rip_opt.world import loads_scenario
from rip_opt.world.scenario import load_scenario

HEAD = """
name = "t"
[workspace]
boundary = [[0, 0], [6, 0], [6, 4], [0, 4]]
[[regions]]
name = "A"
vertices = [[4.5, 0.5], [5.5, 0.5], [5.5, 1.5], [4.5, 1.5]]
[[objects]]
name = "m1"
radius = 0.1
position = [2.0, 1.0]
prior_mean = [2.1, 1.1]
prior_cov = [[0.01, 0], [0, 0.01]]
[task]
ltl = "F grasp(m1)"
"""


def robot(name: str, x: float, y: float) -> str:
    return (f'[[robots]]\nname = "{name}"\nstart = [{x}, {y}, 0.0]\nradius = 0.2\nv_max = 0.5\n'
            f"omega_max = 1.0\nsensing_range = 2.0\n")


def test_a_team_loads_and_its_first_robot_is_the_robot() -> None:
    scenario = loads_scenario(HEAD + robot("r1", 0.5, 0.5) + robot("r2", 0.5, 3.5))
    assert [m.name for m in scenario.team] == ["r1", "r2"]
    assert scenario.robot == scenario.team[0].spec


@pytest.mark.parametrize("text, words", [
    (robot("r1", 0.5, 0.5) + robot("r1", 0.5, 3.5), "duplicate robot name 'r1'"),
    (robot("r1", 0.5, 0.5) + robot("r2", 0.7, 0.6), "robots[1].start: robot 'r2' overlaps robot 'r1'"),
    (robot("r1", 0.5, 0.5) + robot("F", 0.5, 3.5), "robots[1].name"),
    (robot("r1", 0.5, 0.5) + robot("r2", 2.0, 1.0), "robots[1].start: the robot at (2.0, 1.0) overlaps object"),
    (robot("r1", 0.5, 0.5) + '[robot]\nstart = [1, 1, 0]\nradius = 0.2\nv_max = 0.5\nomega_max = 1\n'
     'sensing_range = 2\n', "either one [robot] or a team of [[robots]]"),
])
def test_bad_teams_are_refused_by_name(text: str, words: str) -> None:
    with pytest.raises(ScenarioError, match=words.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        loads_scenario(HEAD + text)


def test_team_size_picks_the_first_robots_and_is_checked() -> None:
    scenario = load_scenario("warehouse_team")
    assert [m.name for m in scenario.team] == ["r1", "r2"] and len(scenario.robots) == 3
    assert [m.name for m in apply_overrides(scenario, {"team_size": 3}).team] == ["r1", "r2", "r3"]
    assert [m.name for m in apply_overrides(scenario, {"team_size": 1}).team] == ["r1"]
    with pytest.raises(ScenarioError, match="team_size: expected an integer from 1 to 3"):
        apply_overrides(scenario, {"team_size": 4})
    faster = apply_overrides(scenario, {"robot": {"v_max": 1.0}})
    assert all(m.spec.v_max == 1.0 for m in faster.robots)


def test_one_robot_is_a_team_of_one() -> None:
    scenario = load_scenario("warehouse")
    assert scenario.robots == () and [m.name for m in scenario.team] == ["r1"]
