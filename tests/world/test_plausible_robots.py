"""Absurd robots and touching shapes are refused at load, with the bound named (issue 25).

A robot that cannot cross its workspace within the time limit used to run for a minute and fail for an
unrelated reason ("not localised after 20 replans"); a 5e-324 m object was refused as "no object fits"; an
object touching the boundary or another object by a rounding gap was accepted while touching an obstacle was
refused.  The reference here is arithmetic on the scenario itself: the diagonal of the workspace's bounding
box over ``v_max`` plus a half turn, and the clearances computed directly.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from rip_opt.errors import ScenarioError
from rip_opt.world import load_scenario
from rip_opt.world.scenario import validate_scenario
from rip_opt.world.scenario_checks import CONTACT, MIN_SIZE


def _with_robot(**changes: float):
    scenario = load_scenario("front")
    return dataclasses.replace(scenario, robot=dataclasses.replace(scenario.robot, **changes))


@pytest.mark.parametrize(("field", "value"), [("v_max", 1e-300), ("omega_max", 1e-9), ("v_max", 0.02)])
def test_a_robot_that_cannot_cross_its_workspace_in_time_is_refused_naming_the_bound(field: str,
                                                                                      value: float) -> None:
    scenario = _with_robot(**{field: value})
    x0, y0, x1, y1 = scenario.workspace.bounds
    crossing = math.hypot(x1 - x0, y1 - y0) / scenario.robot.v_max + math.pi / scenario.robot.omega_max
    assert crossing > scenario.mission.time_limit  # the reference: it really cannot
    with pytest.raises(ScenarioError, match="crossing the workspace once takes at least") as error:
        validate_scenario(dataclasses.replace(scenario, mission=dataclasses.replace(scenario.mission, dt=1e-3)))
    assert f"{scenario.mission.time_limit:g} s" in str(error.value)


def test_a_robot_that_can_cross_in_time_passes() -> None:
    scenario = _with_robot(v_max=0.1)
    x0, y0, x1, y1 = scenario.workspace.bounds
    assert math.hypot(x1 - x0, y1 - y0) / 0.1 + math.pi / scenario.robot.omega_max < scenario.mission.time_limit
    validate_scenario(scenario)


@pytest.mark.parametrize("radius", [5e-324, 1e-6, 0.9 * MIN_SIZE])
def test_submillimetre_objects_are_refused_as_such(radius: float) -> None:
    scenario = load_scenario("front")
    objects = (dataclasses.replace(scenario.objects[0], radius=radius),)
    with pytest.raises(ScenarioError, match="below the smallest accepted"):
        validate_scenario(dataclasses.replace(scenario, objects=objects))


def test_a_submillimetre_robot_is_refused() -> None:
    with pytest.raises(ScenarioError, match=r"robot.radius = .* below the smallest accepted"):
        validate_scenario(_with_robot(radius=1e-4))


@pytest.mark.parametrize("gap", [0.0, 1.8e-15, CONTACT / 2])
@pytest.mark.parametrize("against", ["boundary", "obstacle", "object"])
def test_touching_is_refused_the_same_way_against_everything(gap: float, against: str) -> None:
    scenario = load_scenario("front")
    m1 = scenario.objects[0]
    rho = m1.radius
    if against == "boundary":  # the boundary x = 10
        moved = (dataclasses.replace(m1, true_position=(10.0 - rho - gap, 6.1)),)
    elif against == "obstacle":  # the wall's top edge y = 5.0 (x in [3.5, 6.5])
        moved = (dataclasses.replace(m1, true_position=(5.0, 5.0 + rho + gap)),)
    else:
        twin = dataclasses.replace(m1, name="m2", true_position=(8.1, 6.1 + 2 * rho + gap))
        moved = (m1, twin)
    with pytest.raises(ScenarioError, match=r"touches|strictly inside"):
        validate_scenario(dataclasses.replace(scenario, objects=moved))


@pytest.mark.parametrize("against", ["boundary", "obstacle", "object"])
def test_a_clear_gap_is_accepted_against_everything(against: str) -> None:
    scenario = load_scenario("front")
    m1 = scenario.objects[0]
    rho, gap = m1.radius, 1e-6
    if against == "boundary":
        moved = (dataclasses.replace(m1, true_position=(10.0 - rho - gap, 6.1)),)
    elif against == "obstacle":
        moved = (dataclasses.replace(m1, true_position=(5.0, 5.0 + rho + gap)),)
    else:
        moved = (m1, dataclasses.replace(m1, name="m2", true_position=(8.1, 6.1 + 2 * rho + gap)))
    validate_scenario(dataclasses.replace(scenario, objects=moved, task="F(grasp(m1) & F release(m1, l1))"))
