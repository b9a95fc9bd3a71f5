"""Benchmark study ``ltl``: a thin wrapper of :mod:`rip_opt.sweep.studies.ltl` (whose docstring says
what is measured); the same run as ``rip-opt bench ltl``.

Writes ``sweep_ltl[_quick].csv`` (one row per trial, resumable) and ``.md`` into ``--out-dir``
(default benchmarks/results/).  ``--help`` lists the study's own options.

    python benchmarks/bench_ltl.py [--quick] [--seeds N] [--jobs N] [--dask ADDRESS] [--out-dir D] …
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rip_opt.sweep.studies import ltl as study
from rip_opt.sweep.suites import script_main

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def main(argv: Sequence[str] | None = None) -> int:
    return script_main("ltl", study.__doc__, argv, results_dir=RESULTS_DIR, fail_on_missed_target=True)


if __name__ == "__main__":
    raise SystemExit(main())
