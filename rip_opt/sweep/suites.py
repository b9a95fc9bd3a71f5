"""The runner of the benchmark studies: ``rip-opt bench STUDY`` and every ``benchmarks/bench_*.py``.

:func:`run_suite` asks the study (:mod:`rip_opt.sweep.studies`) for its trials, runs them with
:func:`~rip_opt.sweep.engine.run_trials` into ``<out_dir>/sweep_<study>[_quick].csv`` (resumable:
finished trials are skipped unless ``rerun``) and writes the study's markdown report next to it with
the machine, versions and date.  The output folder is created and checked first
(:func:`rip_opt.output_paths.output_folder`: :class:`~rip_opt.errors.OutputError` when it cannot be),
and option values that name things are checked against the names they may take
(:meth:`~rip_opt.sweep.studies.StudyOption.check`), both before any trial runs.
:func:`script_main` is the whole body of a benchmark script: the common options (``--quick``,
``--seeds``, ``--first-seed``, ``--jobs``, ``--dask``, ``--rerun``, ``--out-dir``) plus the study's own.
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rip_opt.errors import OutputError
from rip_opt.output_paths import check_file, inside, output_folder
from rip_opt.sweep.engine import SweepSummary, run_trials
from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.report import run_header, write_markdown
from rip_opt.sweep.results_file import read_rows
from rip_opt.sweep.studies import STUDIES, StudySettings

SUITES = tuple(STUDIES)
"""The study names, as ``rip-opt bench`` takes them."""
RESULTS_DIR = Path("benchmarks") / "results"
BASE_PACKAGES = ("numpy", "scipy", "casadi", "shapely")
"""Versions every report lists, before the study's own packages."""


@dataclass(frozen=True)
class SuiteOutput:
    """Paths written by :func:`run_suite`, the sweep's summary and whether the study's targets were met."""

    csv: Path
    markdown: Path
    sweep: SweepSummary
    targets_met: bool | None = None


def run_suite(suite: str, out_dir: Path | str, *, quick: bool = False, jobs: int = 1,
              dask_address: str | None = None, rerun: bool = False, seeds: int | None = None,
              families: Sequence[str] | None = None, progress: bool = True, first_seed: int = 0,
              options: Mapping[str, Any] | None = None) -> SuiteOutput:
    """Run one study through the sweep engine and write its CSV and markdown report.

    ``seeds`` seeds per configuration from ``first_seed`` (default: the study's); ``options`` are the
    study's own (:attr:`~rip_opt.sweep.studies.Study.options`); ``families`` is the missions study's
    option of that name.
    """
    study = STUDIES.get(suite)
    if study is None:
        raise SweepError(f"unknown benchmark suite {suite!r}; choose one of {list(SUITES)}")
    if seeds is not None and seeds < 1:
        raise SweepError(f"--seeds must be >= 1, got {seeds}")
    opts = dict(options or {})
    if families:
        if suite != "missions":
            raise SweepError("--families applies to the missions suite only")
        opts["families"] = list(families)
    known = {o.name for o in study.options}
    unknown = sorted(k for k, v in opts.items() if k not in known and v is not None)
    if unknown:
        raise SweepError(f"the {suite} study has no option(s) {unknown}; it takes {sorted(known)}")
    for option in study.options:
        option.check(opts.get(option.name))
    settings = StudySettings(quick=quick, seeds=seeds, first_seed=int(first_seed), options=opts)
    plan = study.plan(settings)
    stem = f"sweep_{suite.replace('-', '_')}" + ("_quick" if quick else "")
    out_dir = output_folder(out_dir)
    csv_path = check_file(inside(out_dir, f"{stem}.csv"), what="result file")
    check_file(inside(out_dir, f"{stem}.md"), what="report")
    summary = run_trials(plan.trials, csv_path, jobs=jobs, dask_address=dask_address, rerun=rerun,
                         progress=progress)
    wanted = {(c.kind, c.config_id, str(s)) for c, s in plan.trials}
    rows = [r for r in read_rows(csv_path) if (r["kind"], r["config_id"], r["seed"]) in wanted]
    errors = [r for r in rows if r["status"] != "ok"]
    header = run_header(tuple(dict.fromkeys(BASE_PACKAGES + study.packages)), {
        "mode": "quick" if quick else "full",
        "execution": f"Dask cluster {dask_address}" if dask_address else f"{jobs} local process(es)",
        "trials": f"{summary.total} ({summary.skipped} resumed from the CSV, {summary.failed} failed now)",
        "sweep wall time": f"{summary.wall_time:.1f} s"})
    result = study.report(rows, settings)
    blocks = [plan.note, *result.blocks]
    if errors:
        blocks.append(f"{len(errors)} trial(s) raised; first: {errors[0]['config_id']} seed {errors[0]['seed']}: "
                      f"{errors[0]['error'].splitlines()[0]}")
    blocks.append(f"CSV (one row per trial): `{csv_path.name}`")
    md = write_markdown(out_dir / f"{stem}.md", f"Benchmark: {study.title}", header, blocks)
    return SuiteOutput(csv=csv_path, markdown=md, sweep=summary, targets_met=result.targets_met)


def script_main(suite: str, doc: str | None, argv: Sequence[str] | None = None, *,
                results_dir: Path = RESULTS_DIR, fail_on_missed_target: bool = False) -> int:
    """The body of ``benchmarks/bench_<suite>.py``: parse the options, run the study, print its report.

    Exit code 0; 1 when ``fail_on_missed_target`` and the study reports a missed target; 2 for bad
    options (argparse's convention).
    """
    study = STUDIES[suite]
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="a few trials that finish in seconds")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per configuration (default per study)")
    parser.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1, -1 = all cores)")
    parser.add_argument("--dask", metavar="ADDRESS", default=None, help="Dask scheduler address")
    parser.add_argument("--rerun", action="store_true", help="run trials again even if the CSV has their rows")
    parser.add_argument("--out-dir", "--out", dest="out_dir", type=Path, default=results_dir,
                        help=f"output folder (default {results_dir})")
    for option in study.options:
        flag = "--" + option.name.replace("_", "-")
        if option.kind is bool:
            parser.add_argument(flag, dest=option.name, action="store_true", default=None, help=option.help)
        else:
            parser.add_argument(flag, dest=option.name, type=option.kind, default=None, help=option.help)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    options = {o.name: getattr(args, o.name) for o in study.options}
    try:
        out = run_suite(suite, args.out_dir, quick=args.quick, jobs=args.jobs, dask_address=args.dask,
                        rerun=args.rerun, seeds=args.seeds, first_seed=args.first_seed, options=options,
                        progress=sys.stderr.isatty())
    except (SweepError, OutputError) as exc:
        parser.error(str(exc))
    sys.stdout.write(out.markdown.read_text(encoding="utf-8") + f"\nCSV: {out.csv}\n")
    return 1 if fail_on_missed_target and out.targets_met is False else 0


__all__ = ["SUITES", "SuiteOutput", "run_suite", "script_main"]
