"""Sweep engine for benchmarks and Monte Carlo studies (local processes or a Dask cluster)."""

from rip_opt.sweep.engine import (
    Measured,
    SweepSummary,
    TrialConfig,
    TrialResult,
    deterministic_columns,
    run_sweep,
    run_trial,
)
from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.results_file import read_rows

__all__ = ["Measured", "SweepError", "SweepSummary", "TrialConfig", "TrialResult", "deterministic_columns",
           "read_rows", "run_sweep", "run_trial"]
