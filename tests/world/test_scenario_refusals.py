"""Load-time refusals found by an input review: overlapping regions, regions no object fits in, names the
task formula cannot use, unknown safety-filter solvers, ``n_cycles = 0``, negative planner seeds and
scenarios built in code with no overrides.  Each case checks the refusal and that the message says
what to change; the reference for "fits" and "overlaps" is shapely on the polygons as written."""

from __future__ import annotations

import dataclasses

import pytest
from scenario_template import scenario_toml
from shapely.geometry import Polygon

import rip_opt
from rip_opt.errors import ParameterError, ScenarioError
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams
from rip_opt.params.planner import TreePlannerParams
from rip_opt.sim.result import MissionStatus
from rip_opt.world.scenario import loads_scenario


def text(regions: str = "", objects: str = "", tail: str = "") -> str:
    return scenario_toml(regions=regions, objects=objects, tail=tail)


def region(name: str, vertices: list[list[float]]) -> str:
    return f'[[regions]]\nname = "{name}"\nvertices = {vertices}\n'


def test_base_loads() -> None:
    assert loads_scenario(text()).region_names == ("l1", "l2")


@pytest.mark.parametrize("vertices", [
    [[0.2, 4.2], [2.0, 4.2], [2.0, 5.8], [0.2, 5.8]],   # contains l1
    [[1.0, 4.8], [1.3, 4.8], [1.3, 5.1], [1.0, 5.1]],   # inside l1
    [[1.6, 4.0], [3.0, 4.0], [3.0, 5.0], [1.6, 5.0]],   # a corner overlap of 0.1 m x 0.5 m
])
def test_overlapping_regions_refused(vertices: list[list[float]]) -> None:
    l1 = Polygon([(0.5, 4.5), (1.7, 4.5), (1.7, 5.5), (0.5, 5.5)])
    assert l1.intersection(Polygon(vertices)).area > 0  # the reference: their interiors meet
    with pytest.raises(ScenarioError, match=r"'shelf'.*overlaps region 'l1'.*disjoint"):
        loads_scenario(text(regions=region("shelf", vertices)))


def test_regions_touching_along_an_edge_load() -> None:
    shelf = [[1.7, 4.5], [2.5, 4.5], [2.5, 5.5], [1.7, 5.5]]
    assert Polygon(shelf).intersection(Polygon([(0.5, 4.5), (1.7, 4.5), (1.7, 5.5), (0.5, 5.5)])).area == 0
    assert "shelf" in loads_scenario(text(regions=region("shelf", shelf))).region_names


@pytest.mark.parametrize("vertices, fits", [
    ([[3.7, 2.7], [4.3, 2.7], [4.3, 3.3], [3.7, 3.3]], False),   # inside the table
    ([[3.3, 2.7], [3.6, 2.7], [3.6, 3.3], [3.3, 3.3]], False),   # 0.2 m strip beside it: every centre within 0.2 m
    ([[3.0, 2.7], [3.6, 2.7], [3.6, 3.3], [3.0, 3.3]], True),    # centres at x < 3.3 are 0.2 m clear
    ([[7.9, 0.5], [8.0, 0.5], [8.0, 1.0], [7.9, 1.0]], False),   # against the boundary, narrower than ρ
])
def test_region_needs_a_free_placement(vertices: list[list[float]], fits: bool) -> None:
    # Reference: shapely, the region less the table and the boundary band, both grown by ρ = 0.2.
    table = Polygon([(3.5, 2.5), (4.5, 2.5), (4.5, 3.5), (3.5, 3.5)]).buffer(0.2)
    inner = Polygon([(0, 0), (8, 0), (8, 6), (0, 6)]).buffer(-0.2)
    assert (Polygon(vertices).intersection(inner).difference(table).area > 0) is fits
    source = text(regions=region("l3", vertices))
    if fits:
        assert "l3" in loads_scenario(source).region_names
    else:
        with pytest.raises(ScenarioError, match=r"'l3'.*no object can be released inside it"):
            loads_scenario(source)


@pytest.mark.parametrize("name", ["F", "G", "U", "R", "V", "X", "true", "false", "GF", "XX", "grasp",
                                  "m 1", "l(1)", "1m", "m-1", "m,1"])
@pytest.mark.parametrize("kind", ["objects", "regions"])
def test_names_the_formula_cannot_use_are_refused(name: str, kind: str) -> None:
    source = text()
    old = 'name = "m1"' if kind == "objects" else 'name = "l1"'
    with pytest.raises(ScenarioError, match=rf"^{kind}\[0\]: name .*(rename|letters, digits)"):
        loads_scenario(source.replace(old, f'name = "{name}"', 1))


@pytest.mark.parametrize("name", ["m_1", "_box", "Fx", "Gripper", "truex", "table0"])
def test_identifier_names_load(name: str) -> None:
    source = text().replace('name = "m1"', f'name = "{name}"', 1).replace("(m1", f"({name}")
    assert loads_scenario(source).objects[0].name == name


def test_unknown_qp_solver_refused_at_load() -> None:
    with pytest.raises(ScenarioError, match=r"qp_solver 'nope' is not available; allowed: DAQP, CLARABEL"):
        loads_scenario(text(tail='[controller]\nqp_solver = "nope"\n'))
    with pytest.raises(ParameterError, match="allowed: DAQP, CLARABEL"):
        ControllerParams(qp_solver="nope")
    assert ControllerParams(qp_solver="clarabel").qp_solver == "clarabel"
    result = rip_opt.run_mission(loads_scenario(text()), controller={"qp_solver": "nope"})
    assert result.status is MissionStatus.INVALID_SCENARIO and "qp_solver" in result.reason


def test_n_cycles_zero_refused() -> None:
    with pytest.raises(ParameterError, match="n_cycles must be at least 1"):
        MissionParams(n_cycles=0)
    result = rip_opt.run_mission(loads_scenario(text()), mission={"n_cycles": 0})
    assert result.status is MissionStatus.INVALID_SCENARIO and "n_cycles" in result.reason
    assert MissionParams(n_cycles=1).n_cycles == 1


def test_negative_planner_seed_refused() -> None:
    with pytest.raises(ParameterError, match="seed must be a non-negative integer"):
        TreePlannerParams(seed=-1)
    result = rip_opt.run_mission(loads_scenario(text()), planner={"seed": -1})
    assert result.status is MissionStatus.INVALID_SCENARIO and "seed" in result.reason


def test_scenario_built_in_code_is_validated_without_overrides() -> None:
    scenario = loads_scenario(text(objects=(
        '[[objects]]\nname = "m2"\nradius = 0.2\nposition = [2.0, 2.0]\nprior_mean = [2.0, 2.0]\n'
        'prior_cov = [[0.01, 0.0], [0.0, 0.01]]\n')))
    m1, m2 = scenario.objects
    clash = dataclasses.replace(scenario, objects=(m1, dataclasses.replace(m2, true_position=m1.true_position)))
    result = rip_opt.run_mission(clash)
    assert result.status is MissionStatus.INVALID_SCENARIO and "overlaps object 'm1'" in result.reason
    assert result.sim_time == 0.0
