"""``rip-opt plan SCENARIO --object NAME``: run the informative tree planner and draw its result.

The planner plans for the disk a mission's agent plans for (:class:`rip_opt.agent.Agent`):
the robot's radius grown by the reactive field's margin, ``r_plan = r + field_margin`` (``[robot]
radius`` and ``[controller] field_margin``), so a plan found here is one the field can follow; the
output names that radius.  Like the runner's first planner call, it starts from the start pose with
the scenario's camera and ``[planner]`` table and no sensed obstacles.

Exit code 0 when a plan reaching ``det Σ_i ≤ ε`` was found, 1 when not, 2 for bad input (an unknown
object, a bad option or output path).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from typing import TYPE_CHECKING, Any

from rip_opt.commands import EXIT_FAILED, EXIT_OK
from rip_opt.commands._input import (
    add_pyrobosim_options,
    check_object,
    check_scenario_source,
    load_cli_scenario,
    load_pyrobosim_args,
)
from rip_opt.output_paths import check_file, figure_formats, writing
from rip_opt.params import from_table

if TYPE_CHECKING:
    from rip_opt.informative import InformativeTreePlanner
    from rip_opt.params.planner import TreePlannerParams
    from rip_opt.world import Scenario


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("plan", help="plan informative waypoints toward an object and draw them")
    parser.add_argument("scenario", nargs="?", help="built-in scenario name or path to a .toml file")
    parser.add_argument("--object", required=True, help="name of the object to localise and grasp")
    parser.add_argument("-o", "--output", default=None, help="PNG file to write (default: no drawing)")
    parser.add_argument("--seed", type=int, default=None, help="sampling seed (default: the scenario's)")
    parser.add_argument("--iterations", type=int, default=None, help="iteration budget (default: the scenario's)")
    parser.add_argument("--time-budget", type=float, default=None, help="seconds (default: the scenario's)")
    add_pyrobosim_options(parser)
    parser.set_defaults(func=run)


def mission_planner(scenario: Scenario, params: TreePlannerParams | None = None) -> InformativeTreePlanner:
    """The informative planner of a mission's first planner call: the scenario's workspace, camera and
    object radii, ``params`` (default the ``[planner]`` table), the disk ``Scenario.planning_radius``, no
    sensed obstacles."""
    from rip_opt.belief import Camera
    from rip_opt.informative import InformativeTreePlanner

    return InformativeTreePlanner(
        scenario.workspace, Camera.for_robot(scenario.robot),
        params if params is not None else scenario.planner,
        robot_radius=scenario.planning_radius,
        object_radii={o.name: o.radius for o in scenario.objects})


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from rip_opt.belief import Belief
    from rip_opt.errors import PlanningError
    from rip_opt.viz.plan_plot import plot_plan

    if args.output is not None:
        check_file(args.output, figure_formats(), "figure")
    check_scenario_source(args)
    if args.pyrobosim is not None:  # --seed also seeds pyrobosim's sampling
        scenario = load_pyrobosim_args(args, None, 0 if args.seed is None else max(0, args.seed)).scenario
    else:
        scenario = load_cli_scenario(args.scenario)
    check_object(scenario, args.object)
    changes: dict[str, Any] = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.iterations is not None:
        changes["max_iterations"] = args.iterations
    if args.time_budget is not None:
        changes["time_budget"] = args.time_budget
    params = from_table(type(scenario.planner), {**dataclasses.asdict(scenario.planner), **changes}, "planner")
    radius = scenario.planning_radius
    disk = (f"robot disk of radius {radius:g} m = robot radius {scenario.robot.radius:g} + controller field_margin "
            f"{scenario.controller.field_margin:g}, as a mission plans")
    planner = mission_planner(scenario, params)
    belief = Belief.from_scenario(scenario)
    try:
        plan = planner.plan(scenario.robot.start_pose, belief, belief.names[belief.index(args.object)],
                            return_tree=args.output is not None)
    except PlanningError as exc:
        raise PlanningError(f"{exc} (planned for the {disk})") from exc
    first = "none" if plan.time_to_first is None else f"{plan.time_to_first:.3f} s"
    grasp = "none" if plan.grasp_point is None else f"({plan.grasp_point[0]:.3f}, {plan.grasp_point[1]:.3f})"
    gap = plan.certified_gap
    certified = (f"J is within {plan.gap_percent:.2f} % of optimal (certified: lower bound "
                 f"{plan.lower_bound:.6g}, at least {plan.min_horizon} moves)\n") if math.isfinite(gap) else (
                 f"no certificate: {plan.bound_reason}\n" if plan.bound_reason else "")
    sys.stdout.write(
        f"{scenario.name}: plan for {plan.object_id}: {plan.status.value}\n"
        f"  planned for the {disk}\n"
        f"  horizon F = {plan.horizon}, cost J = {plan.cost:.6g}, log-det cost = {plan.log_det_cost:.6g}\n"
        f"  {certified}"
        f"  det Σ_i at the end = {plan.final_det:.4e} (ε = {plan.epsilon:.1e}), grasp point {grasp}\n"
        f"  time {plan.time:.3f} s (first feasible {first}), {plan.iterations} iterations, {plan.nodes} nodes, "
        f"{plan.expansions} expansions, stop: {plan.stop_reason}, seed {plan.seed}\n"
    )
    if args.output is not None:
        with writing(args.output, "figure"):
            fig = plot_plan(plan, scenario.workspace, args.output, title=f"{scenario.name}, object {plan.object_id}",
                            robot_radius=radius)
        plt.close(fig)
        sys.stdout.write(f"wrote {args.output}\n")
    return EXIT_OK if plan.succeeded else EXIT_FAILED
