"""pyrobosim worlds as scenarios (issue 17).

References: pyrobosim's own world model, loaded independently with its ``WorldYamlLoader``: the
workspace must cover exactly the floors of its rooms and hallways, every placed object must lie on
that floor and off every furniture footprint, the robot must start at pyrobosim's robot pose; and a
mission on ``test_world.yaml`` judged by its executed word and the clearance recomputed from the
trace (``trace_clearances`` of ``test_indoor_doors``).
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

pyrobosim = pytest.importorskip("pyrobosim")

from test_carry_through_doors import trace_clearances  # noqa: E402

from rip_opt.cli import main  # noqa: E402
from rip_opt.errors import ScenarioError  # noqa: E402
from rip_opt.sim import run_mission  # noqa: E402
from rip_opt.world.pyrobosim_world import PyrobosimOptions, load_pyrobosim_world  # noqa: E402

DATA = Path(os.path.dirname(pyrobosim.__file__)) / "data"
WORLDS = sorted(p.name for p in DATA.glob("*.yaml") if "\nrooms:" in p.read_text(encoding="utf-8"))
TASK = "F(grasp(apple0) & F release(apple0, table0))"


def _pyrobosim_world(name: str) -> object:
    from pyrobosim.core import WorldYamlLoader

    previous = logging.root.manager.disable
    logging.disable(logging.INFO)
    try:
        np.random.seed(0)
        return WorldYamlLoader().from_file(str(DATA / name))
    finally:
        logging.disable(previous)


def test_the_package_ships_example_worlds() -> None:
    assert "test_world.yaml" in WORLDS and len(WORLDS) >= 3


@pytest.mark.parametrize("name", WORLDS)
def test_every_example_world_loads_onto_its_floor(name: str) -> None:
    scenario = load_pyrobosim_world(DATA / name)
    world = _pyrobosim_world(name)
    floors = shapely.union_all([r.polygon for r in world.rooms] + [h.polygon for h in world.hallways])
    robot = world.robots[0].get_pose()
    assert scenario.robot.start_pose[:2] == pytest.approx((robot.x, robot.y))
    assert scenario.robot.radius == pytest.approx(world.robots[0].radius)
    # The workspace minus its wall islands is the floor holding the robot (up to simplification).
    part = next(p for p in getattr(floors, "geoms", [floors]) if p.covers(Point(robot.x, robot.y)))
    walls = [Polygon(o.vertices) for o in scenario.workspace.obstacles if o.name.startswith("wall_")]
    mapped = Polygon(scenario.workspace.boundary).difference(shapely.union_all(walls))
    assert mapped.symmetric_difference(part).area <= 0.01 * part.area
    footprints = {loc.name: loc.polygon for loc in world.locations}
    assert scenario.objects
    for obj in scenario.objects:
        centre = Point(obj.true_position)
        assert part.buffer(-obj.radius + 1e-6).covers(centre), obj.name
        for loc_name, foot in footprints.items():
            assert foot.distance(centre) >= obj.radius - 1e-6, (obj.name, loc_name)
    names = {o.name for o in world.objects}
    assert set(scenario.object_names) <= names
    for region in scenario.workspace.regions:
        assert region.name in footprints


def test_a_seed_gives_one_scenario() -> None:
    a = load_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(seed=3))
    b = load_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(seed=3))
    assert [o.true_position for o in a.objects] == [o.true_position for o in b.objects]


def test_prior_spread_is_the_parameter() -> None:
    scenario = load_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(prior_std=0.4))
    for obj in scenario.objects:
        assert np.allclose(obj.prior_cov, 0.16 * np.eye(2))


def test_bad_files_are_scenario_errors(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="does not exist"):
        load_pyrobosim_world(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("rooms: [1, 2\n", encoding="utf-8")
    with pytest.raises(ScenarioError):
        load_pyrobosim_world(broken)
    with pytest.raises(ScenarioError, match="prior_std"):
        PyrobosimOptions(prior_std=-1.0)


def test_cli_needs_a_task_with_pyrobosim(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["run", "--pyrobosim", str(DATA / "test_world.yaml"), "--out", str(tmp_path)]) == 2
    assert "--task" in capsys.readouterr().err
    assert main(["run", "front", "--pyrobosim", str(DATA / "test_world.yaml"), "--task", TASK]) == 2


@pytest.mark.slow
def test_test_world_moves_an_object_between_rooms() -> None:
    scenario = load_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(task=TASK))
    world = _pyrobosim_world("test_world.yaml")
    # apple0 starts at my_desk in the bedroom; table0 stands in the kitchen.
    assert world.get_object_by_name("apple0").parent.parent.parent.name == "bedroom"
    assert world.get_location_by_name("table0").parent.name == "kitchen"
    result = run_mission(scenario, seed=0)
    assert result.success, result.summary()
    assert [sorted(w.letter) for w in result.word] == [["grasp(apple0)"], ["release(apple0, table0)"]]
    robot, carried = trace_clearances(scenario, result)
    assert robot >= 0.0 and carried >= 0.0 and math.isfinite(carried)
    final = result.trace.object_positions[-1, scenario.object_names.index("apple0")]
    assert scenario.workspace.region("table0").geometry.covers(Point(final))
