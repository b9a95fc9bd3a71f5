"""Missions on pyrobosim's packaged worlds (issues 17 and 26), judged independently: every object grasped and
carried, cross-room tasks (the word checked by the task's own semantics, :func:`rip_opt.sim.audit.task_accepts`),
the clearance recomputed from the trace for robot and carried object, and the benchmark's quick run.

The world-import checks are in test_pyrobosim_worlds.py (the suite's two workers share the two files); the
second seed of each cross-room task runs with ``RIP_OPT_LONG_TESTS=1``.
"""

from __future__ import annotations

import csv
import dataclasses
import logging
import math
import os
from pathlib import Path

import pytest
from shapely.geometry import Point

pyrobosim = pytest.importorskip("pyrobosim")

from long_tests import long_test  # noqa: E402
from pyrobosim_cases import DATA, PACKAGED, TASK, imported_world, pyrobosim_world  # noqa: E402
from test_carry_through_doors import trace_clearances  # noqa: E402

from rip_opt.sim import run_mission  # noqa: E402
from rip_opt.sim.audit import task_accepts, trace_clearance  # noqa: E402
from rip_opt.world.pyrobosim_world import (  # noqa: E402
    PyrobosimOptions,
    load_pyrobosim_world,
)


@pytest.mark.slow  # one mission per object of the world; test_world and pddlstream's (40 s) with RIP_OPT_LONG_TESTS=1
@pytest.mark.parametrize("name", [pytest.param(n, marks=long_test) if n in ("test_world", "pddlstream_simple_world")
                                  else n for n in PACKAGED])
def test_a_grasp_and_the_following_carry_of_every_object_collide_with_nothing(name: str) -> None:
    """Each object grasped where the import put it and carried to the region nearest to it (its own
    location's, as a rule): the run succeeds and the trace's clearance, recomputed against the true
    geometry for robot and carried object alike, is non-negative."""
    scenario = imported_world(name).scenario
    for obj in scenario.objects:
        start = Point(obj.true_position)
        region = min(scenario.workspace.regions, key=lambda r: r.geometry.distance(start)).name
        task = f"F(grasp({obj.name}) & F release({obj.name}, {region}))"
        result = run_mission(dataclasses.replace(scenario, task=task), seed=0)
        assert result.success and result.collision is None, (obj.name, region, result.summary())
        robot, carried = trace_clearances(scenario, result)
        assert robot >= 0.0 and carried >= 0.0, (obj.name, robot, carried)

#: Cross-room tasks per world: single moves, two objects, ``G !grasp``, until orderings, and pyrobosim's
#: vocabulary (rooms, categories).
MISSIONS = (
    ("test_world", "F(grasp(apple0) & F release(apple0, table0))"),
    ("test_world", "F(grasp(water0) & F release(water0, kitchen))"),
    ("test_world", "G !grasp(gala) & F(grasp(banana0) & F release(banana0, counter0))"),
    ("test_world", "(!grasp(water1) U release(soda, bathroom)) & F(grasp(water1) & F release(water1, table0))"),
    ("test_world_multirobot", "F(grasp(soda) & F release(soda, my_desk))"),
    ("test_world_multirobot", "G !grasp(water1) & F(grasp(apple0) & F release(apple0, kitchen))"),
    ("pddlstream_simple_world", "F(grasp(apple1) & F release(apple1, desk0))"),
    ("pddlstream_simple_world",
     "F(grasp(water1) & F release(water1, counter0)) & F(grasp(banana1) & F release(banana1, table0))"),
    ("roscon_2024_workshop_world", "F(grasp(waste) & F release(waste, trash))"),
    ("roscon_2024_workshop_world",
     "F(grasp(bread0) & F release(bread0, table)) & F(grasp(soda0) & F release(soda0, desk))"),
    ("roscon_2024_workshop_world", "(!grasp(waste1) U release(snacks0, charger)) & F grasp(waste1)"),
)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "task", "seed"), [pytest.param(*case, 1, marks=long_test) if seed else (*case, 0)
                                                     for case in MISSIONS for seed in (0, 1)])
def test_cross_room_tasks_succeed_and_the_word_is_accepted(name: str, task: str, seed: int) -> None:
    imported = imported_world(name, seed, task)
    scenario = imported.scenario
    result = run_mission(scenario, seed=seed)
    assert result.success, result.summary()
    assert result.collision is None
    assert task_accepts(scenario.task, result.letters)  # the independent semantics, not the automaton
    assert trace_clearance(scenario, result) >= 0.0


@pytest.mark.slow
def test_test_world_moves_an_object_between_rooms() -> None:
    scenario = load_pyrobosim_world(DATA / "test_world.yaml", PyrobosimOptions(task=TASK))
    world = pyrobosim_world("test_world.yaml")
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


@pytest.mark.slow
def test_bench_pyrobosim_quick(tmp_path: Path) -> None:
    from test_mission_benchmarks import _main

    # one world here (its missions are this file's other tests' kind); the four with RIP_OPT_LONG_TESTS=1
    worlds = PACKAGED if os.environ.get("RIP_OPT_LONG_TESTS") else ("roscon_2024_workshop_world",)
    assert _main("bench_pyrobosim")(["--quick", "--worlds", ",".join(worlds), "--out-dir", str(tmp_path)]) == 0
    with (tmp_path / "pyrobosim_quick.csv").open(newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == len(worlds) and {r["world"] for r in rows} == set(worlds)
    assert not any(r["collision"] == "True" for r in rows)
    assert all(r["accepted"] == "True" and r["status"] == "success" for r in rows), rows
    md = (tmp_path / "pyrobosim_quick.md").read_text(encoding="utf-8")
    assert f"| all | {len(worlds)}/{len(worlds)} | 0 |" in md
    with pytest.raises(SystemExit):
        _main("bench_pyrobosim")(["--quick", "--worlds", "no_such_world", "--out-dir", str(tmp_path)])


logging.getLogger("rip_opt.world.pyrobosim_world").setLevel(logging.ERROR)
