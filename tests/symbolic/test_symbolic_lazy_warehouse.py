"""The built-in ``warehouse`` scenario: its layout, and the lazy controller's plan for its task.

Checked independently of the controller: the geometry with shapely, the plan's word with the
lasso semantics of test_symbolic_oracle.py.  (The full mission is run by ``rip-opt run warehouse``.)
"""

from __future__ import annotations

from shapely.geometry import Point, Polygon
from test_symbolic_oracle import holds

from rip_opt.symbolic import SymbolicController, parse_ltl
from rip_opt.symbolic.controller import AutomatonMethod
from rip_opt.world import builtin_scenarios, load_scenario


def test_warehouse_layout() -> None:
    assert "warehouse" in builtin_scenarios()
    scenario = load_scenario("warehouse")
    assert len(scenario.objects) == 8 and len(scenario.region_names) == 8 and scenario.unknown_obstacles
    assert Polygon(scenario.workspace.boundary).bounds == (0.0, 0.0, 16.0, 16.0)
    # the task sends object i to bin i; some object lies in another object's bin (Fix mode)
    targets = {f"m{i}": f"bin{i}" for i in range(1, 9)}
    for obj, region in targets.items():
        assert f"release({obj}, {region})" in scenario.task
    bins = {r.name: Polygon(r.vertices) for r in scenario.workspace.regions}
    squatters = [(o.name, name) for o in scenario.objects for name, poly in bins.items()
                 if poly.contains(Point(o.true_position)) and targets[o.name] != name]
    assert ("m8", "bin1") in squatters


def test_warehouse_task_is_planned_lazily_and_the_plan_satisfies_it() -> None:
    scenario = load_scenario("warehouse")
    controller = SymbolicController(scenario.task, scenario.object_names, scenario.region_names)
    assert controller.method is AutomatonMethod.LAZY
    done = []
    while (action := controller.next_action()) is not None:
        done.append(action)
        controller.report_success(action)
    assert len(done) == 16
    assert holds(parse_ltl(scenario.task), [a.letter for a in done], [frozenset()])
