"""Benchmark study ``refine``: a thin wrapper of :mod:`rip_opt.sweep.studies.refine` (whose docstring says
what is measured); the same run as ``rip-opt bench refine``.

Writes ``sweep_refine[_quick].csv`` (one row per trial, resumable) and ``.md`` into ``--out-dir``
(default benchmarks/results/).  ``--help`` lists the study's own options.

    python benchmarks/bench_refine.py [--quick] [--seeds N] [--jobs N] [--dask ADDRESS] [--out-dir D] …
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from rip_opt.sweep.studies import refine as study
from rip_opt.sweep.suites import script_main

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def main(argv: Sequence[str] | None = None) -> int:
    return script_main("refine", study.__doc__, argv, results_dir=RESULTS_DIR)


if __name__ == "__main__":
    raise SystemExit(main())
