"""Scenario loading: the built-ins load, and every kind of bad input is rejected with a message naming it."""

from __future__ import annotations

import copy
import sys
from importlib import resources
from typing import Any

import pytest

from rip_opt.errors import ScenarioError
from rip_opt.world import builtin_scenarios, load_scenario, parse_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def front_data() -> dict[str, Any]:
    text = resources.files("rip_opt.world.scenarios").joinpath("front.toml").read_text()
    return tomllib.loads(text)


def test_builtins_listed_and_load() -> None:
    names = builtin_scenarios()
    assert "front" in names
    for name in names:
        scenario = load_scenario(name)
        assert scenario.name == name
        assert scenario.objects, name


def test_front_matches_the_paper_figure() -> None:
    s = load_scenario("front")
    assert s.object_names == ("m1",)
    assert s.region_names == ("l1",)
    assert s.task == "F(grasp(m1) & F release(m1, l1))"
    assert len(s.unknown_obstacles) >= 2
    assert s.objects[0].prior_mean != s.objects[0].true_position


def test_load_from_path(tmp_path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(resources.files("rip_opt.world.scenarios").joinpath("front.toml").read_text())
    assert load_scenario(path).workspace.bounds == (0.0, 0.0, 10.0, 8.0)
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "missing.toml")
    with pytest.raises(ScenarioError, match=r"unknown scenario 'nope'.*front"):
        load_scenario("nope")


def mutate(path: list[Any], value: Any) -> dict[str, Any]:
    data = copy.deepcopy(front_data())
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


DELETE = object()

BAD_INPUTS = [
    (["robot", "speed"], 1.0, r"robot: unknown key\(s\) speed"),
    (["colour"], "red", r"scenario: unknown key\(s\) colour"),
    (["objects", 0, "size"], 1.0, r"objects\[0\]: unknown key\(s\) size"),
    (["robot", "radius"], DELETE, r"robot: missing required key\(s\) radius"),
    (["task"], DELETE, r"missing required key\(s\) task"),
    (["robot", "v_max"], "fast", r"robot.v_max: expected a number"),
    (["objects", 0, "position"], [1.0], r"objects\[0\].position: expected a list of 2 numbers"),
    (["task", "ltl"], 3, r"task.ltl: expected a non-empty string"),
    (["objects", 0, "position"], [6.8, 1.8], r"objects\[0\].*overlaps obstacle 'crate'"),
    (["objects", 0, "position"], [4.0, 4.7], r"objects\[0\].*overlaps obstacle 'wall'"),
    (["robot", "start"], [2.6, 3.0, 0.0], r"robot.start.*overlaps obstacle 'rock'"),
    (["regions", 0, "vertices"], [[9.0, 7.0], [11.0, 7.0], [11.0, 7.5]], r"region 'l1' is not inside"),
    (["objects", 0, "prior_cov"], [[0.3, 0.1], [0.0, 0.3]], r"objects\[0\].prior_cov.*symmetric"),
    (["objects", 0, "prior_cov"], [[0.3, 0.0], [0.0, -0.3]], r"objects\[0\].prior_cov.*positive definite"),
    (["objects", 0, "prior_mean"], [float("nan"), 1.0], r"objects\[0\].prior_mean\[0\]: must be finite"),
    (["robot", "sensing_range"], float("nan"), r"robot.sensing_range: must be finite"),
    (["planner", ], {"p_v": 1.0}, r"planner.*p_v must lie in \[0, 1\)"),
    (["planner", ], {"budget": 3}, r"planner: unknown key\(s\) budget"),
    (["controller", ], {"alpha": "big"}, r"controller.alpha: expected a number"),
    (["unknown_obstacles", 1, "type"], "blob", r"unknown_obstacles\[1\].type: expected 'polygon'"),
    # the estimate must be where the robot can plan around it (the truth may differ)
    (["objects", 0, "prior_mean"], [5.0, 4.7], r"objects\[0\].*prior_mean.*inside the known obstacle 'wall'"),
    (["objects", 0, "prior_mean"], [10.5, 6.0], r"objects\[0\].*prior_mean.*outside the workspace"),
    # a camera that cannot see an object from where the gripper takes it (robot 0.25 + object 0.2)
    (["robot", "sensing_range"], 0.45, r"sensing_range \(0.45 m\) is not longer than the grasp distance"),
    # touching the boundary is refused like touching an obstacle
    (["robot", "start"], [0.25, 1.0, 0.0], r"robot.start.*not strictly inside the workspace"),
]


@pytest.mark.parametrize(("path", "value", "message"), BAD_INPUTS)
def test_bad_scenarios_rejected(path: list[Any], value: Any, message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        parse_scenario(mutate(path, value))


def test_overlapping_objects_rejected() -> None:
    data = front_data()
    second = dict(data["objects"][0], name="m2", position=[8.2, 6.2])
    data["objects"].append(second)
    with pytest.raises(ScenarioError, match=r"objects\[1\] \('m2'\) touches or overlaps object 'm1'"):
        parse_scenario(data)


def test_duplicate_names_rejected() -> None:
    data = front_data()
    data["regions"][0]["name"] = "m1"
    with pytest.raises(ScenarioError, match="duplicate name 'm1'"):
        parse_scenario(data)


def test_unknown_nonconvex_polygon_must_be_familiar() -> None:
    data = front_data()
    data["unknown_obstacles"][0] = {
        "name": "ell", "type": "polygon", "familiar": False,
        "vertices": [[6.0, 1.0], [7.0, 1.0], [7.0, 1.4], [6.4, 1.4], [6.4, 2.0], [6.0, 2.0]],
    }
    with pytest.raises(ScenarioError, match="must be convex"):
        parse_scenario(data)


def test_invalid_toml_reports_location(tmp_path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("[robot\nradius = 1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)
