"""Sweep engine for benchmarks and Monte Carlo studies (local processes or a Dask cluster).

Layout (imports point down this list only):

- :mod:`rip_opt.sweep.suites`: the runner, ``run_suite(study, …)`` and ``script_main`` — what
  ``rip-opt bench STUDY`` and every ``benchmarks/bench_<study>.py`` call (one path per study);
- :mod:`rip_opt.sweep.engine`: ``run_sweep`` / ``run_trials`` / ``run_trial`` (resumable CSV, joblib
  processes or Dask);
- :mod:`rip_opt.sweep.studies`: one module per study with its trial kinds, plan and report —
  ``cbf_qp`` (owned with the reactive layer), ``refine`` (with the refinement), ``planner`` (with the
  informative planner), ``ltl`` (with the symbolic layer), ``missions`` (with the simulator).  A new
  measurement goes into its study's module; a new study is a new module listed in
  :data:`rip_opt.sweep.studies.STUDIES` and a thin script;
- :mod:`rip_opt.sweep.trial` (value types), :mod:`rip_opt.sweep.report` (markdown, statistics),
  :mod:`rip_opt.sweep.results_file` (the CSV), :mod:`rip_opt.sweep.cbf_instances` and
  :mod:`rip_opt.sweep.random_scenarios` (seeded problem generators), :mod:`rip_opt.sweep.errors`.
"""

from rip_opt.sweep.engine import (
    Measured,
    SweepSummary,
    TrialConfig,
    TrialResult,
    deterministic_columns,
    run_sweep,
    run_trial,
    run_trials,
)
from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.results_file import read_rows
from rip_opt.sweep.trial import TrialStatus

__all__ = ["Measured", "SweepError", "SweepSummary", "TrialConfig", "TrialResult", "TrialStatus",
           "deterministic_columns", "read_rows", "run_sweep", "run_trial", "run_trials"]
