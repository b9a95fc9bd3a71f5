"""``rip-opt list`` and ``rip-opt show``: the built-in scenarios and a drawing of one."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rip_opt.commands._input import load_cli_scenario
from rip_opt.output_paths import check_file, figure_formats, safe_stem, writing


def register(subparsers: Any) -> None:
    listing = subparsers.add_parser(
        "list", help="list the built-in scenarios",
        description="List the built-in scenarios, one line each: the name (give it to show, plan or run) and what "
                    "the scenario is about.")
    listing.set_defaults(func=run_list)
    show = subparsers.add_parser(
        "show", help="draw a scenario (built-in name or TOML path)",
        description="Draw a scenario without running it: boundary, known obstacles (black), unknown obstacles "
                    "(grey, hatched), regions, the objects with their prior 1-sigma and 3-sigma ellipses, the "
                    "robot and its sensing range; print its size and task.")
    show.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    show.add_argument("-o", "--output", default=None,
                      help="figure to write: .png, .pdf, .svg, ... (default: SCENARIO.png)")
    show.set_defaults(func=run_show)


def run_list(args: argparse.Namespace) -> int:
    from rip_opt.world import builtin_scenarios

    for name, description in builtin_scenarios().items():
        sys.stdout.write(f"{name:26s} {description}\n")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from rip_opt.viz.scenario_plot import plot_scenario

    formats = figure_formats()
    if args.output is not None:
        check_file(args.output, formats, "figure")
    scenario = load_cli_scenario(args.scenario)
    output = args.output or f"{safe_stem(scenario.name)}.png"
    with writing(output, "figure"):
        plot_scenario(scenario, output)
    sys.stdout.write(
        f"{scenario.name}: {len(scenario.objects)} object(s), {len(scenario.workspace.regions)} region(s), "
        f"{len(scenario.workspace.obstacles)} known and {len(scenario.unknown_obstacles)} unknown obstacle(s)\n"
        f"task: {scenario.task}\nwrote {output}\n"
    )
    return 0
