"""Monte Carlo study of whole missions (issues 7 and 8): random variants of each scenario family.

For every family (default: front, replan_occluded, replan_mean_shift, replan_invalid_waypoint) and
seed (default 200 seeds), the mission runs on the seeded random variant of the family's scenario
(:func:`rip_opt.sweep.random_scenarios.random_scenario`: 2–4 random unknown obstacles, prior mean
drawn from the prior), through the sweep engine (resumable CSV, ``--jobs`` processes or ``--dask``).
Per family the report gives success rate, actions, replans by condition, Fix actions, minimum and
median clearance, median path length, simulated and wall time, and the fraction of grasps whose
true object lay in the 3-σ ellipse.  ``--quick``: two seeds of front with a 0.5 s planner budget.

    python benchmarks/bench_missions.py [--quick] [--seeds N] [--families a,b] [--jobs N] [--dask ADDR]
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from rip_opt.sweep.suites import run_suite

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="two missions, finishes in seconds")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per family (default 200, quick 2)")
    parser.add_argument("--families", default=None, help="comma-separated base scenarios")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--dask", default=None, metavar="ADDRESS")
    parser.add_argument("--rerun", action="store_true")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    families = [f.strip() for f in args.families.split(",") if f.strip()] if args.families else None
    out = run_suite("missions", args.out_dir, quick=args.quick, jobs=args.jobs, dask_address=args.dask,
                    rerun=args.rerun, seeds=args.seeds, families=families, progress=sys.stderr.isatty())
    sys.stdout.write(out.markdown.read_text(encoding="utf-8") + f"\nCSV: {out.csv}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
