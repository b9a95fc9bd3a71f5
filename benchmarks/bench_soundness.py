"""Benchmark study ``soundness``: a thin wrapper of :mod:`rip_opt.sweep.studies.soundness` (whose docstring says
what is measured); the same run as ``rip-opt bench soundness``.

Writes ``sweep_soundness[_quick].csv`` (one row per trial, resumable) and ``.md`` into ``--out-dir``
(default benchmarks/results/).  ``--help`` lists the study's own options.

    python benchmarks/bench_soundness.py [--quick] [--seeds N] [--jobs N] [--dask ADDRESS] [--out-dir D] …

``--missions-only`` leaves out the hard informative instances (the second half of the report).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from rip_opt.sweep.studies import soundness as study
from rip_opt.sweep.suites import script_main

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    missions_only = "--missions-only" in args
    args = [a for a in args if a != "--missions-only"]
    code = script_main("soundness", study.__doc__, args, results_dir=RESULTS_DIR, fail_on_missed_target=True)
    if missions_only:
        return code
    # The informative half of issue 11 (hard instances: planner cost over the best known) belongs to the
    # planner's own generator; it joins this report when benchmarks/_hard_informative.py provides it.
    try:
        from _hard_informative import hard_study
    except ImportError:
        sys.stdout.write("\nHard informative instances: not available (benchmarks/_hard_informative.py missing).\n")
        return code
    quick = "--quick" in args
    _, summary = hard_study(quick)
    ok = (summary["median_cost_over_best"] <= 1.05 and summary["worst_cost_over_best"] <= 1.25
          and summary["no_path_where_strong_found"] == 0)
    lines = ["", "Hard informative instances (benchmarks/_hard_informative.py; default cost over the best of "
             "default and 10x iterations without pruning, both refined; targets median <= 1.05, worst <= 1.25, "
             f"no 'no path' where the strong run finds one): {'met' if ok else 'NOT met'}", "",
             "| figure | value |", "|---|---|"]
    lines += [f"| {key} | {value:.4g} |" for key, value in summary.items()]
    sys.stdout.write("\n".join(lines) + "\n")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
