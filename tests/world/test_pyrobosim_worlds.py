"""pyrobosim worlds as scenarios (issues 17 and 26).

References: pyrobosim's own world model, loaded independently with its ``WorldYamlLoader``: the
workspace must cover exactly its free floor (closed hallways out), every placed object must lie on
that floor and off every furniture footprint, the robot must start at pyrobosim's robot pose; the
planner's own grasp check (:class:`rip_opt.informative.grasp.GraspCircle` on the planning world of
:func:`rip_opt.informative.model.build_world`, planning disk ``Scenario.planning_radius``); missions on
the four packaged worlds judged by the independent semantics of the executed word
(:func:`rip_opt.sim.audit.task_accepts`) and the clearance recomputed from the trace; the command line
run as a subprocess under a timeout; pyrobosim's loader reading back the final state.
"""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry import Point, Polygon

pyrobosim = pytest.importorskip("pyrobosim")

from pyrobosim_cases import DATA, PACKAGED, TASK, imported_world, pyrobosim_world  # noqa: E402

from rip_opt.belief import Belief  # noqa: E402
from rip_opt.cli import main  # noqa: E402
from rip_opt.errors import ScenarioError  # noqa: E402
from rip_opt.informative.grasp import GraspCircle  # noqa: E402
from rip_opt.informative.model import build_world  # noqa: E402
from rip_opt.world.pyrobosim_world import (  # noqa: E402
    PyrobosimOptions,
    free_floor,
    import_pyrobosim_world,
    load_pyrobosim_world,
    read_pyrobosim,
    rewrite_task,
    write_pyrobosim_world,
)

WORLDS = sorted(p.name for p in DATA.glob("*.yaml") if "\nrooms:" in p.read_text(encoding="utf-8"))


def test_the_package_ships_example_worlds() -> None:
    assert {f"{name}.yaml" for name in PACKAGED} <= set(WORLDS)


@pytest.mark.parametrize("name", WORLDS)
def test_every_example_world_loads_onto_its_floor(name: str) -> None:
    scenario = load_pyrobosim_world(DATA / name)
    world = pyrobosim_world(name)
    floors = free_floor(world)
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
    assert set(scenario.object_names) <= {o.name for o in world.objects}
    for region in scenario.workspace.regions:
        assert region.name in footprints or region.name in {r.name for r in world.rooms}


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
@pytest.mark.parametrize("name", PACKAGED)
def test_every_location_is_a_usable_region_or_named_in_a_warning(name: str) -> None:
    imported = imported_world(name)
    scenario = imported.scenario
    world = pyrobosim_world(f"{name}.yaml")
    regions = {r.name: r.geometry for r in scenario.workspace.regions}
    smallest = min(o.radius for o in scenario.objects)
    free = scenario.workspace.free_space(smallest).region
    for loc in world.locations:
        if loc.name in regions:
            region = regions[loc.name]
            # usable: it touches its furniture and holds a free spot for an object
            assert region.distance(loc.polygon) <= 1e-6, loc.name
            assert region.intersection(free).area > 0, loc.name
        else:
            assert any(loc.name in w for w in imported.warnings), (loc.name, imported.warnings)
    for room in world.rooms:
        assert room.name in regions or any(room.name in w for w in imported.warnings), room.name
    # roscon's table: one region around it from all four navigation poses, not a strip at the first one
    if name == "roscon_2024_workshop_world":
        table = regions["table"]
        for nav in world.get_location_by_name("table").nav_poses:
            assert table.buffer(1e-6).covers(Point(nav.x, nav.y))


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("name", PACKAGED)
def test_every_object_is_graspable_at_the_start(name: str, seed: int) -> None:
    scenario = imported_world(name, seed).scenario
    belief = Belief.from_scenario(scenario)
    radii = {o.name: o.radius for o in scenario.objects}
    radius = scenario.planning_radius
    assert radius == pytest.approx(scenario.robot.radius + scenario.controller.field_margin)
    for i, obj in enumerate(scenario.objects):
        planning = build_world(scenario.workspace, (), radius, belief, radii, i, scenario.planner.objects_as_obstacles)
        circle = GraspCircle(belief.mean[i], radius + obj.radius, planning.grasp_space)
        assert circle.has_free_point, obj.name
        # ... and from some of those grasp directions the robot turns with it in the gripper touching nothing:
        r, rho = scenario.robot.radius, obj.radius
        others = [Point(o.true_position).buffer(o.radius) for o in scenario.objects if o.name != obj.name]
        turn = scenario.workspace.free_space(r + 2 * rho, ()).region.difference(
            shapely.union_all([d.buffer(r + 2 * rho) for d in others]))
        directions = (circle.free_points - belief.mean[i]) / (radius + rho)
        stands = belief.mean[i] + (r + rho) * directions
        assert shapely.intersects_xy(turn, stands[:, 0], stands[:, 1]).any(), obj.name


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
def test_closed_locations_leave_their_objects_out_and_tasks_say_why() -> None:
    imported = imported_world("test_world")
    assert "fuji" not in imported.scenario.object_names
    assert any("fuji" in w and "closed" in w for w in imported.warnings)
    assert "trash" not in imported.scenario.region_names
    with pytest.raises(ScenarioError, match="closed"):
        import_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(task="F grasp(fuji)"))
    with pytest.raises(ScenarioError, match="closed"):
        import_pyrobosim_world(DATA / "test_world.yaml",
                               PyrobosimOptions(task="F(grasp(gala) & F release(gala, trash))"))


def _variant(tmp_path: Path, replace: dict[str, str]) -> Path:
    text = (DATA / "test_world.yaml").read_text(encoding="utf-8")
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "variant.yaml"
    path.write_text(text, encoding="utf-8")  # $DATA in its metadata still names pyrobosim's data folder
    return path


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
def test_closed_hallways_are_obstacles_and_the_free_space_matches_pyrobosim(tmp_path: Path) -> None:
    # close both hallways into the bedroom: it falls off the robot's part of the world
    closed = ("    conn_angle: 0.0\n    offset: 0.8\n    is_open: True", "      - [2.5, 3.0]\n    is_open: True")
    path = _variant(tmp_path, {c: c.replace("is_open: True", "is_open: False") for c in closed})
    imported = import_pyrobosim_world(path)
    world = read_pyrobosim(path)
    assert sum(not h.is_open for h in world.hallways) == 2
    ours = Polygon(imported.scenario.workspace.boundary).difference(shapely.union_all(
        [Polygon(o.vertices) for o in imported.scenario.workspace.obstacles if o.name.startswith("wall_")]))
    theirs = world.total_sensing_polygon  # pyrobosim's free space: floors minus closed hallways
    robot = world.robots[0].get_pose()
    part = next(p for p in getattr(theirs, "geoms", [theirs]) if p.covers(Point(robot.x, robot.y)))
    assert len(getattr(theirs, "geoms", [theirs])) == 2
    assert ours.symmetric_difference(part).area <= 0.01 * part.area
    assert "apple0" not in imported.scenario.object_names  # on my_desk in the bedroom
    assert any("bedroom" in w for w in imported.warnings)
    with pytest.raises(ScenarioError, match="cannot reach"):
        import_pyrobosim_world(path, PyrobosimOptions(task=TASK))


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
def test_an_open_trash_can_beside_the_table_is_a_region_or_merged_never_dropped(tmp_path: Path) -> None:
    # trash's navigation pose (0.9, 0.6) lies in the square at table0's (0.85, 0.25): it comes second
    closed = "    is_open: False\n    is_locked: False\n"
    path = _variant(tmp_path, {closed: closed.replace("False\n    is_locked", "True\n    is_locked")})
    imported = import_pyrobosim_world(path, PyrobosimOptions(task="F(grasp(fuji) & F release(fuji, trash))"))
    regions = imported.scenario.region_names
    assert "fuji" in imported.scenario.object_names
    assert "trash" in regions or any("trash" in w and "reads as" in w for w in imported.warnings)
    assert "release(fuji, " in imported.scenario.task


def test_a_hallway_too_narrow_for_the_planning_disk_is_named_with_the_shortfall(tmp_path: Path) -> None:
    path = _variant(tmp_path, {"    width: 0.5\n": "    width: 0.25\n"})
    imported = import_pyrobosim_world(path)
    said = [w for w in imported.warnings if "hall_bathroom_bedroom" in w]
    assert said and "0.25 m wide" in said[0] and "0.05 m more" in said[0]


def test_margins_scale_with_a_small_robot() -> None:
    scenario = imported_world("test_world").scenario
    assert scenario.robot.radius == pytest.approx(0.1)
    assert scenario.controller.field_margin == pytest.approx(0.05)
    c = scenario.controller
    assert c.field_margin >= c.lookahead + max(c.margin, c.lookahead) - 1e-12
    assert c.carry_barriers  # the pair passes the hallways it fits through
    assert not load_pyrobosim_world(DATA / "test_world.yaml", tables={"controller": {"carry_barriers": False}}
                                    ).controller.carry_barriers  # the table has the last word
    # the 0.5 m hallway fits the planning disk: no warning about it
    assert not any("hallway" in w for w in imported_world("test_world").warnings)


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
def test_other_robots_are_known_obstacles() -> None:
    scenario = imported_world("test_world_multirobot").scenario
    world = pyrobosim_world("test_world_multirobot.yaml")
    obstacles = {o.name: o for o in scenario.workspace.obstacles}
    for other in world.robots[1:]:
        pose = other.get_pose()
        disk = Polygon(obstacles[f"{other.name}_robot"].vertices)
        assert disk.covers(Point(pose.x, pose.y).buffer(0.9 * other.radius))
    second = import_pyrobosim_world(DATA / "test_world_multirobot.yaml", PyrobosimOptions(robot_name="robot1"))
    assert "robot0_robot" in {o.name for o in second.scenario.workspace.obstacles}
    assert second.scenario.robot.radius == pytest.approx(0.08)


def test_pyrobosim_vocabulary_is_rewritten_and_shown() -> None:
    task = "F(grasp(apple) & F release(apple, kitchen)) & F(grasp(water0) & F release(water0, counter0_left))"
    imported = imported_world("test_world", 0, task)
    rewritten = imported.scenario.task
    assert "grasp(apple)" not in rewritten and "(grasp(apple0) | grasp(gala))" in rewritten
    assert "release(apple0, table0)" in rewritten and "release(gala, kitchen)" in rewritten
    assert "release(water0, counter0)" in rewritten
    assert [atom for atom, _ in imported.rewrites] == ["grasp(apple)", "release(apple, kitchen)",
                                                        "release(water0, counter0_left)"]
    assert "grasp(apple) -> (grasp(apple0) | grasp(gala))" in imported.report()


def test_rewrite_keeps_names_and_reports_left_out_ones() -> None:
    task, rewrites = rewrite_task("G !grasp(a0) & F release(a0, r)", ["a0"], ["r"], {"a": ["a0"]}, {}, {})
    assert task == "G !grasp(a0) & F release(a0, r)" and rewrites == ()
    task, rewrites = rewrite_task("F grasp(a)", ["a0", "a1"], [], {"a": ["a0", "a1"]}, {}, {})
    assert task == "F (grasp(a0) | grasp(a1))" and rewrites == (("grasp(a)", "(grasp(a0) | grasp(a1))"),)
    with pytest.raises(ScenarioError, match="closed"):
        rewrite_task("F grasp(x)", ["a0"], [], {}, {}, {"x": "x is closed"})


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


def test_the_final_state_loads_back_in_pyrobosim(tmp_path: Path) -> None:
    imported = imported_world("test_world")
    out = write_pyrobosim_world(imported, tmp_path / "final.yaml", (0.5, 0.2, 1.0),
                                {"apple0": ("table0", (0.6, 0.3)), "water0": ("kitchen", (0.3, 0.5))})
    world = read_pyrobosim(out)  # pyrobosim's own loader
    apple = world.get_object_by_name("apple0")
    assert apple is not None and apple.parent.parent.name == "table0"
    water = world.get_object_by_name("water0")
    assert water is not None and water.parent.parent.parent.name == "kitchen"
    assert world.get_object_by_name("banana1").parent.parent.name == "counter0"  # not moved
    pose = world.get_robot_by_name("robot").get_pose()
    assert (pose.x, pose.y, pose.get_yaw()) == pytest.approx((0.5, 0.2, 1.0))


def test_cli_needs_a_task_with_pyrobosim(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["run", "--pyrobosim", str(DATA / "test_world.yaml"), "--out", str(tmp_path)]) == 2
    assert "--task" in capsys.readouterr().err
    assert main(["run", "front", "--pyrobosim", str(DATA / "test_world.yaml"), "--task", TASK]) == 2
    assert main(["run", "front", "--robot", "robot1"]) == 2
    assert "only apply with --pyrobosim" in capsys.readouterr().err


def test_show_suggests_pyrobosim_for_a_yaml_file(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", str(DATA / "test_world.yaml")]) == 2
    assert f"--pyrobosim {DATA / 'test_world.yaml'}" in capsys.readouterr().err


@pytest.mark.slow  # a few seconds: pyrobosim loads and imports of whole worlds
def test_show_and_plan_read_pyrobosim_worlds(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    figure = tmp_path / "world.png"
    assert main(["show", "--pyrobosim", str(DATA / "test_world.yaml"), "--task", "F grasp(apple)",
                 "--prior-std", "0.1", "--seed", "1", "-o", str(figure)]) == 0
    out = capsys.readouterr().out
    assert figure.is_file() and "grasp(apple) -> (grasp(apple0) | grasp(gala))" in out and "closed" in out
    assert main(["plan", "--pyrobosim", str(DATA / "test_world.yaml"), "--object", "banana0",
                 "--sensing-range", "2.0", "--region-size", "0.6"]) == 0
    assert "planned for the robot disk of radius 0.15 m" in capsys.readouterr().out


def _run_cli(args: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "rip_opt", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout, check=False)


@pytest.mark.slow
def test_the_cli_process_exits_on_a_world_with_sensor_threads(tmp_path: Path) -> None:
    """roscon's robot carries a lidar whose thread pyrobosim starts on load; the process must still end."""
    final = tmp_path / "final.yaml"
    done = _run_cli(["run", "--pyrobosim", str(DATA / "roscon_2024_workshop_world.yaml"), "--task",
                     "F(grasp(waste0) & F release(waste0, dumpster))", "--out", str(tmp_path),
                     "--world-out", str(final)], tmp_path, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "SUCCESS" in done.stdout and final.is_file()
    world = read_pyrobosim(final)
    assert world.get_object_by_name("waste0").parent.parent.name == "dumpster"


@pytest.mark.slow
def test_the_show_process_exits_on_a_world_with_sensor_threads(tmp_path: Path) -> None:
    done = _run_cli(["show", "--pyrobosim", str(DATA / "test_world_multirobot.yaml"), "-o",
                     str(tmp_path / "w.png")], tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr


logging.getLogger("rip_opt.world.pyrobosim_world").setLevel(logging.ERROR)
