"""Release regressions found by a mission review, each checked independently of the runner: success needs
the executed word accepted by the LTL lasso semantics (``holds``, ``word · ∅^ω`` or a lasso of the word),
every release letter's object centre inside its region (shapely, from the trace) and non-negative true
clearance of robot and carried object to every obstacle (shapely, from the trace).

* a corner region whose centroid the combined disk cannot reach: the object's centre reaches the region;
* the centroid inside a known obstacle, or under an unknown one sensed on the way: another free spot;
* another object on the centroid and the task forbidding to touch it: another spot of the region
  (the robot may stand outside the region, only the object's centre must be inside);
* a missed grasp's reason says what the robot observed, not the true position.
"""

from __future__ import annotations

import numpy as np
import pytest
from scenario_template import scenario_toml
from shapely.geometry import Point, Polygon
from test_symbolic_oracle import holds

import rip_opt
from rip_opt.sim.result import MissionResult, MissionStatus
from rip_opt.symbolic.parser import parse_ltl
from rip_opt.world.scenario import Scenario, loads_scenario

M2_ON_L1 = """[[objects]]
name = "m2"
radius = 0.2
position = [1.1, 5.0]
prior_mean = [1.1, 5.0]
prior_cov = [[0.001, 0.0], [0.0, 0.001]]
"""


def scenario(name: str, task: str, extra: str = "", regions: str = "", objects: str = "") -> Scenario:
    return loads_scenario(scenario_toml(name, task, extra=extra, regions=regions, objects=objects))


def accepted(task: str, letters: tuple[frozenset[str], ...]) -> bool:
    formula = parse_ltl(task)
    word = list(letters)
    return holds(formula, word, [frozenset()]) or any(holds(formula, word[:i], word[i:]) for i in range(len(word)))


def true_clearance(sc: Scenario, result: MissionResult) -> float:
    """Least distance of the robot disk and the carried object's disk to the boundary and every obstacle."""
    trace = result.trace
    outline = Polygon(sc.workspace.boundary)
    worst = np.inf
    for k in range(0, len(trace.times), 2):
        bodies = [(trace.poses[k, :2], sc.robot.radius)]
        held = int(trace.holding[k])
        if held >= 0:
            bodies.append((trace.object_positions[k, held], sc.objects[held].radius))
        for centre, radius in bodies:
            p = Point(float(centre[0]), float(centre[1]))
            worst = min(worst, outline.exterior.distance(p) - radius if outline.contains(p) else -radius)
            for obstacle in sc.all_obstacles:
                g = obstacle.geometry
                worst = min(worst, -radius if g.contains(p) else g.distance(p) - radius)
    return float(worst)


def check_success(sc: Scenario, result: MissionResult) -> None:
    assert result.status is MissionStatus.SUCCESS, result.summary()
    assert accepted(sc.task, result.letters), result.summary()
    assert true_clearance(sc, result) >= -1e-9
    names = list(sc.object_names)
    for step in result.word:
        for atom in step.letter:
            if atom.startswith("release("):
                obj, region = atom[len("release("):-1].split(", ")
                k = min(int(np.searchsorted(result.trace.times, step.time + 1e-9)), len(result.trace.times) - 1)
                centre = result.trace.object_positions[k, names.index(obj)]
                assert sc.workspace.region(region).geometry.covers(Point(*centre)), (atom, centre)


CORNER = '[[regions]]\nname = "l3"\nvertices = [[7.3, 0.0], [8.0, 0.0], [8.0, 0.7], [7.3, 0.7]]\n'
AROUND_TABLE = '[[regions]]\nname = "l3"\nvertices = [[2.9, 1.9], [5.1, 1.9], [5.1, 4.1], [2.9, 4.1]]\n'
POT = '[[unknown_obstacles]]\nname = "pot"\ntype = "circle"\ncenter = [1.1, 5.0]\nradius = 0.15\n'


def test_corner_region_the_combined_disk_cannot_centre_on() -> None:
    sc = scenario("creg", "F(grasp(m1) & F release(m1, l3))", regions=CORNER)
    # The combined disk (0.45 m) does not fit at the centroid (0.35 m from two walls).
    assert Point(7.65, 0.35).distance(Polygon(sc.workspace.boundary).exterior) < 0.45
    check_success(sc, rip_opt.run_mission(sc))


def test_centroid_inside_a_known_obstacle() -> None:
    sc = scenario("regobs", "F(grasp(m1) & F release(m1, l3))", regions=AROUND_TABLE)
    assert sc.workspace.obstacles[0].geometry.contains(Point(4.0, 3.0))
    result = rip_opt.run_mission(sc)
    check_success(sc, result)
    final = result.trace.object_positions[-1, 0]
    assert sc.workspace.obstacles[0].geometry.distance(Point(*final)) >= sc.objects[0].radius - 1e-9


def test_centroid_under_an_unknown_obstacle() -> None:
    sc = scenario("ucenter", "F(grasp(m1) & F release(m1, l1))", extra=POT)
    result = rip_opt.run_mission(sc)
    check_success(sc, result)
    final = result.trace.object_positions[-1, 0]
    assert Point(1.1, 5.0).distance(Point(*final)) >= 0.15 + 0.2 - 1e-9


@pytest.mark.parametrize("task", [
    "F(grasp(m1) & F release(m1, l1)) & G !grasp(m2)",
    "GF release(m1, l1) & GF release(m1, l2) & G !grasp(m2)",
])
def test_another_spot_beside_an_untouchable_blocker(task: str) -> None:
    sc = scenario("gffix", task, objects=M2_ON_L1)
    result = rip_opt.run_mission(sc)
    check_success(sc, result)
    assert "grasp(m2)" not in {a for letter in result.letters for a in letter}
    # The reference free spot of the review: (1.6, 5.0) is 0.1 m inside l1 and clears m2 by 0.1 m.
    assert Polygon([(0.5, 4.5), (1.7, 4.5), (1.7, 5.5), (0.5, 5.5)]).contains(Point(1.6, 5.0))
    assert all(np.linalg.norm(result.trace.object_positions[k, 0] - [1.1, 5.0]) >= 0.4 - 1e-6
               for k in range(len(result.trace.times)))


def test_missed_grasp_reason_tells_what_the_robot_observed() -> None:
    sc = scenario("miss", "F grasp(m1)")
    result = rip_opt.run_mission(sc, mission={"grasp_tolerance": 1e-4, "time_limit": 120.0})
    missed = [a for a in result.actions if not a.success and a.atom == "grasp(m1)"]
    assert missed, result.summary()
    for action in missed:
        assert "true" not in action.reason and "not found at its estimate" in action.reason, action.reason
