"""Sweep engine: many seeded trials, one result row each, local processes or a Dask cluster.

A trial is ``run_trial(config, seed) -> TrialResult``: a pure function of picklable primitive
inputs (a :class:`TrialConfig` — kind, config id and JSON parameters — and an integer seed) whose
output is picklable primitive values.  Every solver a trial needs (CasADi, IPOPT, cvxpy) is built
inside the trial, hence inside the worker process that runs it; nothing is shared between processes.

:func:`run_sweep` runs the Cartesian product ``configs × seeds`` (:func:`run_trials` an explicit
list), skips the trials whose ``(kind, config_id, seed)`` row is already in the output CSV (resume)
unless ``rerun``, and appends one row per trial as results arrive, in the order of the list, so
serial, ``jobs=N`` and Dask runs write the same file.  A trial that raises becomes a row with
``status = "failed"`` and the exception text in ``error``; the sweep goes on.  Row columns:
``kind, config_id, seed, status, error``, the trial's deterministic values, then its timings
prefixed ``wall_`` (the only columns that may differ between runs with the same seeds).

The trial kinds are those of the studies (:data:`rip_opt.sweep.studies.TRIAL_KINDS`); the value
types are in :mod:`rip_opt.sweep.trial`.  Imports point one way: ``engine → studies → trial``.
"""

from __future__ import annotations

import logging
import time
import traceback
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.results_file import ResultFile
from rip_opt.sweep.studies import TRIAL_KINDS
from rip_opt.sweep.trial import (
    TIMING_PREFIX,
    Measured,
    Scalar,
    TrialConfig,
    TrialFunction,
    TrialResult,
    TrialStatus,
)

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class SweepSummary:
    """What :func:`run_sweep` did: ``total`` trials, ``skipped`` (already in the file), ``ran``, ``failed``."""

    out_csv: Path
    total: int
    skipped: int
    ran: int
    failed: int
    wall_time: float


def _check_scalar(name: str, value: Any) -> Scalar:
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value
    try:  # numpy scalars
        item = value.item()
    except AttributeError:
        item = None
    if isinstance(item, bool | int | float | str):
        return item
    raise SweepError(f"trial value {name!r} must be a bool, int, float or str, got {type(value).__name__}")


def run_trial(config: TrialConfig, seed: int) -> TrialResult:
    """Run one trial in this process; an exception becomes a failed result with its text."""
    function = TRIAL_KINDS.get(config.kind)
    try:
        if function is None:
            raise SweepError(f"unknown trial kind {config.kind!r}; known: {sorted(TRIAL_KINDS)}")
        measured = function(config.params, int(seed))
        values = tuple((str(k), _check_scalar(k, v)) for k, v in measured.values.items())
        timings = tuple((str(k), float(v)) for k, v in measured.timings.items())
    except Exception as exc:  # a failed trial is data: record it, the sweep goes on
        text = f"{type(exc).__name__}: {exc}"
        logger.warning("trial %s/%s seed %d failed: %s", config.kind, config.config_id, seed, text)
        logger.debug("%s", traceback.format_exc())
        return TrialResult(config.kind, config.config_id, int(seed), TrialStatus.FAILED, text, (), ())
    return TrialResult(config.kind, config.config_id, int(seed), TrialStatus.OK, "", values, timings)


def _results(pending: list[tuple[TrialConfig, int]], jobs: int, dask_address: str | None,
             connect_timeout: float) -> Iterator[TrialResult]:
    if jobs == 1 and dask_address is None:
        for config, seed in pending:
            yield run_trial(config, seed)
        return
    import joblib

    with ExitStack() as stack:
        n_jobs = jobs
        if dask_address is not None:
            try:
                from distributed import Client
            except ImportError as exc:
                raise SweepError("--dask needs dask[distributed]: pip install 'rip_opt[dask]'") from exc
            try:
                client = stack.enter_context(Client(dask_address, timeout=connect_timeout))
            except (OSError, TimeoutError) as exc:
                raise SweepError(f"cannot connect to the Dask scheduler at {dask_address!r}: {exc}") from exc
            logger.info("running on Dask cluster %s", client)
            stack.enter_context(joblib.parallel_config(backend="dask"))
            n_jobs = -1
        parallel = joblib.Parallel(n_jobs=n_jobs, return_as="generator")
        yield from parallel(joblib.delayed(run_trial)(config, seed) for config, seed in pending)


def run_sweep(configs: Sequence[TrialConfig], seeds: Iterable[int], out_csv: Path | str, *, jobs: int = 1,
              dask_address: str | None = None, rerun: bool = False, progress: bool = True,
              connect_timeout: float = 20.0) -> SweepSummary:
    """Run every ``(config, seed)`` trial of ``configs × seeds`` not yet in ``out_csv`` (module docstring).

    ``jobs`` worker processes (joblib; 1 = in this process, −1 = all cores); ``dask_address`` (e.g.
    ``"tcp://10.0.0.5:8786"``) runs the trials on that Dask cluster instead; ``rerun`` replaces
    existing rows of these trials instead of skipping them; ``connect_timeout`` (s) bounds the wait
    for the Dask scheduler.
    """
    seed_list = [int(s) for s in seeds]
    if len(set(seed_list)) != len(seed_list):
        raise SweepError("seeds must be distinct")
    ids = [(c.kind, c.config_id) for c in configs]
    if len(set(ids)) != len(ids):
        raise SweepError("every config needs a distinct (kind, config_id)")
    return run_trials([(c, s) for c in configs for s in seed_list], out_csv, jobs=jobs, dask_address=dask_address,
                      rerun=rerun, progress=progress, connect_timeout=connect_timeout)


def run_trials(trials: Sequence[tuple[TrialConfig, int]], out_csv: Path | str, *, jobs: int = 1,
               dask_address: str | None = None, rerun: bool = False, progress: bool = True,
               connect_timeout: float = 20.0) -> SweepSummary:
    """Like :func:`run_sweep` for an explicit list of ``(config, seed)`` trials (rows in this order).

    Distinct configs must have distinct ``(kind, config_id)``; a trial ``(kind, config_id, seed)``
    may appear only once.
    """
    started = time.perf_counter()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs == 0 or jobs < -1:
        raise SweepError(f"jobs must be a positive integer or -1 (all cores), got {jobs!r}")
    unknown = sorted({c.kind for c, _ in trials} - set(TRIAL_KINDS))
    if unknown:
        raise SweepError(f"unknown trial kind(s) {unknown}; known: {sorted(TRIAL_KINDS)}")
    trials = [(c, int(s)) for c, s in trials]
    by_id: dict[tuple[str, str], TrialConfig] = {}
    for config, _ in trials:
        if by_id.setdefault((config.kind, config.config_id), config) != config:
            raise SweepError(f"two different configs share the id {config.kind}/{config.config_id}")
    wanted = {(c.kind, c.config_id, s) for c, s in trials}
    if len(wanted) != len(trials):
        raise SweepError("a (kind, config_id, seed) trial is listed twice")
    out = ResultFile(Path(out_csv))
    if rerun:
        out.drop(wanted)
    done = out.keys() & wanted
    pending = [(c, s) for c, s in trials if (c.kind, c.config_id, s) not in done]
    logger.info("sweep: %d trials, %d already in %s", len(trials), len(done), out.path)
    failed = 0
    from tqdm.auto import tqdm

    with tqdm(total=len(trials), initial=len(done), disable=not progress, unit="trial",
              desc=out.path.stem) as bar:
        for result in _results(pending, jobs, dask_address, connect_timeout):
            out.append(result.row())
            failed += 0 if result.ok else 1
            bar.update(1)
    return SweepSummary(out_csv=out.path, total=len(trials), skipped=len(done), ran=len(pending),
                        failed=failed, wall_time=time.perf_counter() - started)


def deterministic_columns(row: Mapping[str, Any]) -> dict[str, Any]:
    """The row without its ``wall_*`` timing columns (what must repeat for the same seeds)."""
    return {k: v for k, v in row.items() if not k.startswith(TIMING_PREFIX)}



__all__ = ["Measured", "Scalar", "SweepSummary", "TrialConfig", "TrialFunction", "TrialResult", "TrialStatus",
           "deterministic_columns", "run_sweep", "run_trial", "run_trials"]
