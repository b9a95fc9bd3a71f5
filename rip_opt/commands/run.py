"""``rip-opt run``: run a mission, print its summary, write the figure (and optionally a GIF)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("run", help="run a mission on a scenario and draw it")
    parser.add_argument("scenario", help="built-in scenario name or path to a .toml file")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    parser.add_argument("--out", default=".", help="folder for the figure (default: current folder)")
    parser.add_argument("--gif", action="store_true", help="also write an animation (GIF)")
    parser.add_argument("--html", metavar="FILE", help="also write the run as one self-contained HTML viewer page")
    parser.add_argument("--mcap", metavar="FILE", help="also write the run as an MCAP log (Foxglove schemas)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from rip_opt.sim import run_mission
    from rip_opt.viz.mission_plot import animate_mission, plot_mission
    from rip_opt.world import load_scenario

    scenario = load_scenario(args.scenario)
    result = run_mission(scenario, seed=args.seed)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    figure = out / f"{scenario.name}_seed{args.seed}.png"
    plt.close(plot_mission(scenario, result, figure))
    sys.stdout.write(result.summary() + f"\nwrote {figure}\n")
    if args.gif:
        gif = animate_mission(scenario, result, out / f"{scenario.name}_seed{args.seed}.gif")
        sys.stdout.write(f"wrote {gif}\n")
    if args.html or args.mcap:
        from rip_opt.viz import mission_html, mission_mcap

        if args.html:
            mission_html(result, scenario, path=args.html)
            sys.stdout.write(f"wrote {args.html}\n")
        if args.mcap:
            mission_mcap(result, args.mcap, scenario)
            sys.stdout.write(f"wrote {args.mcap}\n")
    return 0 if result.success else 1
