"""``rip-opt run``: run a mission, print its summary, write the figure (and optionally a GIF).

The figure is ``OUT/<name>_seed<N>.png`` with ``<name>`` the scenario's name reduced to safe file-name
characters (:func:`rip_opt.output_paths.safe_stem`), so nothing is written outside ``--out``.
Exit code 0 when the mission succeeds, 1 when it fails, 2 for bad input, a task the scenario's names
cannot satisfy included (see :mod:`rip_opt.cli`).
"""

from __future__ import annotations

import argparse
import sys
from datetime import datetime
from typing import Any

from rip_opt.commands import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from rip_opt.commands._input import add_pyrobosim_options, check_scenario_source, load_cli_scenario, load_pyrobosim_args
from rip_opt.errors import ParameterError
from rip_opt.output_paths import check_file, inside, output_folder, safe_stem, writing


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("run", help="run a mission on a scenario and draw it")
    parser.add_argument("scenario", nargs="?", help="built-in scenario name or path to a .toml file")
    parser.add_argument("--task", help="the LTL task (replaces the scenario's; required with --pyrobosim)")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    parser.add_argument("--team-size", type=int, default=None, metavar="N",
                        help="a team scenario ([[robots]]): run its first N robots (default: its team_size)")
    parser.add_argument("--world", choices=("sim", "irsim"), default="sim",
                        help="the world the robot runs in: sim (built-in, default) or irsim (IR-SIM, extra irsim)")
    parser.add_argument("--out", default=".", help="folder for the figure (default: current folder)")
    parser.add_argument("--gif", action="store_true", help="also write an animation (GIF)")
    parser.add_argument("--html", metavar="FILE", help="also write the run as one self-contained HTML viewer page")
    parser.add_argument("--mcap", metavar="FILE", help="also write the run as an MCAP log (Foxglove schemas)")
    parser.add_argument("--mcap-start", metavar="TIME", default=None,
                        help="wall-clock time of the MCAP log's start, ISO 8601 (2026-01-01T09:00:00Z) or Unix "
                             "seconds (default: now); the simulated time stays in the log")
    add_pyrobosim_options(parser)
    parser.add_argument("--world-out", metavar="FILE.yaml", default=None,
                        help="with --pyrobosim: write the final state as a pyrobosim world file")
    parser.set_defaults(func=run)


def _start_time(text: str | None) -> datetime | float | None:
    """``--mcap-start``: Unix seconds or an ISO 8601 date-time (naive = UTC)."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        pass
    try:
        return datetime.fromisoformat(text)
    except ValueError:
        raise ParameterError(f"--mcap-start {text!r} is neither an ISO 8601 date-time (e.g. 2026-01-01T09:00:00Z) "
                             "nor Unix seconds") from None


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from rip_opt.sim import MissionStatus, apply_overrides, run_mission
    from rip_opt.viz.mission_plot import animate_mission, plot_mission

    if not 0 <= args.seed < 2**63:
        raise ParameterError(f"--seed must be an integer in [0, 2^63), got {args.seed}")
    for extra, suffix in ((args.html, "html"), (args.mcap, "mcap")):
        if extra:
            check_file(extra, (suffix,), f"--{suffix} file")
    start = _start_time(args.mcap_start)
    check_scenario_source(args)
    if args.world_out is not None:
        if args.pyrobosim is None:
            raise ParameterError("--world-out only applies with --pyrobosim WORLD.yaml")
        check_file(args.world_out, ("yaml", "yml"), "--world-out file")
    if args.task is not None and not args.task.strip():
        raise ParameterError('--task is empty; give an LTL task, e.g. --task "F(grasp(a) & F release(a, r1))", '
                             "or leave --task out to run the scenario's own task")
    imported = None
    if args.pyrobosim is not None:
        if not args.task:
            raise ParameterError('--pyrobosim needs --task "…" (an LTL task over the world\'s objects, categories, '
                                 "locations and rooms)")
        imported = load_pyrobosim_args(args, args.task, args.seed)
        scenario = imported.scenario
    else:
        scenario = load_cli_scenario(args.scenario)
        if args.task is not None:
            scenario = apply_overrides(scenario, {"task": args.task})  # validated like any override
        if args.team_size is not None:
            scenario = apply_overrides(scenario, {"team_size": args.team_size})
    out = output_folder(args.out)
    stem = f"{safe_stem(scenario.name)}_seed{args.seed}"
    figure = inside(out, f"{stem}.png")
    result = run_mission(scenario, seed=args.seed, world=args.world)
    if result.status in (MissionStatus.INVALID_SCENARIO, MissionStatus.INVALID_TASK):
        # bad input: nothing to draw; a positioned error keeps its caret line under the formula
        lines = [line.rstrip() for line in result.reason.splitlines() if line.strip()]
        sys.stderr.write("rip-opt: error: " + "\n".join(lines) + "\n")
        return EXIT_BAD_INPUT
    with writing(figure, "figure"):
        plt.close(plot_mission(scenario, result, figure))
    sys.stdout.write(result.summary() + f"\nwrote {figure}\n")
    if args.gif:
        gif_path = inside(out, f"{stem}.gif")
        with writing(gif_path, "animation"):
            gif = animate_mission(scenario, result, gif_path)
        sys.stdout.write(f"wrote {gif}\n")
    if args.html or args.mcap:
        from rip_opt.viz import mission_html, mission_mcap

        if args.html:
            with writing(args.html, "--html file"):
                mission_html(result, scenario, path=args.html)
            sys.stdout.write(f"wrote {args.html}\n")
        if args.mcap:
            with writing(args.mcap, "--mcap file"):
                mission_mcap(result, args.mcap, scenario, start_time=start)
            sys.stdout.write(f"wrote {args.mcap}\n")
    if imported is not None and args.world_out is not None:
        from rip_opt.world.pyrobosim_world import write_pyrobosim_world

        with writing(args.world_out, "--world-out file"):
            write_pyrobosim_world(imported, args.world_out, result.trace.poses[-1], released_objects(result))
        sys.stdout.write(f"wrote {args.world_out}\n")
    return EXIT_OK if result.success else EXIT_FAILED


def released_objects(result: Any) -> dict[str, tuple[str, tuple[float, float]]]:
    """Object → (region of its last release, final position), for the objects whose last action was a
    successful release into a region (a :class:`~rip_opt.sim.MissionResult`)."""
    last: dict[str, Any] = {}
    for action in result.actions:
        if action.success:
            last[action.object] = action
    names = list(result.trace.object_names)
    final = result.trace.object_positions[-1]
    out = {}
    for name, action in last.items():
        if action.kind == "release" and action.region and name in names:
            x, y = final[names.index(name)]
            out[name] = (str(action.region), (float(x), float(y)))
    return out
