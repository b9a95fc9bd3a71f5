"""``rip-opt bench SUITE``: benchmark suites and the Monte Carlo mission study through the sweep engine.

Every suite writes ``sweep_<suite>[_quick].csv`` (one row per trial, resumable: finished trials are
skipped unless ``--rerun``) and a markdown report with machine, versions and date into ``--out``.
``--jobs N`` runs the trials in N local processes, ``--dask ADDRESS`` on a Dask cluster (needs the
``dask`` extra).  Suites are described in :mod:`rip_opt.sweep.suites`.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

SUITES = ("cbf-qp", "refine", "planner", "ltl", "missions", "soundness")
"""The studies of :mod:`rip_opt.sweep.studies` (kept literal so the command line starts without importing them;
a test checks it against ``rip_opt.sweep.suites.SUITES``)."""


def plain(text: str) -> str:
    """Docstring text as a terminal shows it: reStructuredText literals ````x```` and roles ``:mod:`x``` unmarked."""
    text = re.sub(r":[a-z]+:`~?([^`]*)`", r"\1", text)
    return re.sub(r"``([^`]*)``", r"\1", text)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("bench", help="run a benchmark suite or the Monte Carlo mission study",
                                   description=plain(__doc__.split("\n\n")[0]))
    parser.add_argument("suite", choices=SUITES, help="which benchmark to run")
    parser.add_argument("--quick", action="store_true", help="a few trials that finish in seconds")
    parser.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1, -1 = all cores)")
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="Dask scheduler address (e.g. tcp://host:8786) to run the trials on")
    parser.add_argument("--rerun", action="store_true", help="run trials again even if the CSV has their rows")
    parser.add_argument("--out", type=Path, default=Path("benchmarks") / "results",
                        help="output folder (default benchmarks/results)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per configuration (default per suite)")
    parser.add_argument("--families", default=None,
                        help="missions only: comma-separated base scenarios (default front and the replan ones)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from rip_opt.sweep.suites import run_suite

    families = [f.strip() for f in args.families.split(",") if f.strip()] if args.families else None
    output = run_suite(args.suite, args.out, quick=args.quick, jobs=args.jobs, dask_address=args.dask,
                       rerun=args.rerun, seeds=args.seeds, families=families, progress=not args.no_progress)
    sys.stdout.write(output.markdown.read_text(encoding="utf-8") + f"\nCSV: {output.csv}\nreport: {output.markdown}\n")
    return 0
