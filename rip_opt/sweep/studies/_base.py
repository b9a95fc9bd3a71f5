"""What a study is (:class:`Study`) and the helpers its trials and reports share.

A study owns its trial kinds (``kind -> function(params, seed) -> Measured``), its plan (which
``(config, seed)`` trials to run for the :class:`StudySettings` asked) and its report (markdown blocks
computed from the CSV rows, with whether its targets were met).  Study modules import this module
and :mod:`rip_opt.sweep.trial` only, never the engine or the runner.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.report import shifted_geometric_mean
from rip_opt.sweep.trial import TrialConfig, TrialFunction

Row = dict[str, str]
"""One CSV row as read back (every cell a string)."""


@dataclass(frozen=True)
class StudyOption:
    """A study-specific option (``--name`` on its benchmark script): ``kind`` is ``int``, ``float``,
    ``str`` (comma-separated lists are parsed by the plan) or ``bool`` (a flag).

    An option that names things (scenarios, …) gives ``names``: a function returning the names it
    accepts, checked by :meth:`check` before any trial runs; with ``file_suffix`` (e.g. ``".toml"``) a
    path to an existing file with that suffix is accepted too.  ``item`` is what one name is called in
    the message (e.g. ``"family"``).
    """

    name: str
    kind: type
    help: str
    names: Callable[[], Sequence[str]] | None = None
    file_suffix: str | None = None
    item: str = "name"

    def check(self, value: Any) -> None:
        """Raise :class:`SweepError` naming the first unknown name in ``value`` (a comma-separated string or
        a list) and the known ones; nothing to check when the option has no ``names`` or ``value`` is None."""
        if self.names is None or value is None:
            return
        given = [p.strip() for p in value.split(",")] if isinstance(value, str) else [str(p).strip() for p in value]
        known = tuple(self.names())
        for name in given:
            if not name or name in known or self._is_file(name):
                continue
            alternative = f", or the path of an existing {self.file_suffix} file" if self.file_suffix else ""
            raise SweepError(f"--{self.name.replace('_', '-')}: unknown {self.item} {name!r}; known: "
                             f"{', '.join(known)}{alternative}")

    def _is_file(self, name: str) -> bool:
        if self.file_suffix is None or not name.endswith(self.file_suffix):
            return False
        try:
            return Path(name).is_file()
        except (OSError, ValueError):
            return False


@dataclass(frozen=True)
class StudySettings:
    """What the caller asked: ``quick`` sizes, ``seeds`` (count, ``None`` = the study's default) starting
    at ``first_seed``, and the study's own ``options`` (keys among its :class:`StudyOption` names)."""

    quick: bool = False
    seeds: int | None = None
    first_seed: int = 0
    options: Mapping[str, Any] = field(default_factory=dict)

    def seed_range(self, quick_default: int, full_default: int) -> tuple[int, ...]:
        """``first_seed, …`` (``seeds`` of them, else the default of this mode)."""
        count = self.seeds or (quick_default if self.quick else full_default)
        return tuple(range(self.first_seed, self.first_seed + count))

    def option(self, name: str, default: Any) -> Any:
        """The option's value, ``default`` when not given."""
        value = self.options.get(name)
        return default if value is None else value

    def int_list(self, name: str, default: Sequence[int]) -> tuple[int, ...]:
        """A comma-separated integer option (e.g. ``"10,20"``) as a tuple, ``default`` when not given."""
        value = self.options.get(name)
        if value is None:
            return tuple(default)
        try:
            out = tuple(int(part) for part in str(value).split(",") if part.strip())
        except ValueError as exc:
            raise SweepError(f"--{name} must be comma-separated integers, got {value!r}") from exc
        if not out or min(out) < 0:
            raise SweepError(f"--{name} must list non-negative integers, got {value!r}")
        return out


@dataclass(frozen=True)
class StudyPlan:
    """The trials of one run, in the order their rows are written, and a note for the report."""

    trials: tuple[tuple[TrialConfig, int], ...]
    note: str

    @classmethod
    def product(cls, configs: Iterable[TrialConfig], seeds: Iterable[int], note: str) -> StudyPlan:
        """Every config with every seed (config-major)."""
        seed_list = tuple(int(s) for s in seeds)
        return cls(tuple((c, s) for c in configs for s in seed_list), note)

    def __add__(self, other: StudyPlan) -> StudyPlan:
        return StudyPlan(self.trials + other.trials, " ".join(n for n in (self.note, other.note) if n))


@dataclass(frozen=True)
class StudyReport:
    """Markdown blocks of a report and whether the study's targets were met (``None``: no target)."""

    blocks: tuple[str, ...]
    targets_met: bool | None = None


@dataclass(frozen=True)
class Study:
    """One benchmark study: its name (``rip-opt bench NAME``), trial kinds, plan and report."""

    name: str
    title: str
    kinds: Mapping[str, TrialFunction]
    plan: Callable[[StudySettings], StudyPlan]
    report: Callable[[Sequence[Row], StudySettings], StudyReport]
    packages: tuple[str, ...] = ("numpy", "scipy")
    options: tuple[StudyOption, ...] = ()


# --------------------------------------------------------------------------- helpers of trials


def take(params: Mapping[str, Any], allowed: set[str], kind: str) -> dict[str, Any]:
    """``params`` as a dict; raises on a key outside ``allowed``."""
    unknown = sorted(set(params) - allowed)
    if unknown:
        raise SweepError(f"{kind} trial: unknown parameter(s) {unknown}; allowed: {sorted(allowed)}")
    return dict(params)


def median_time(call: Callable[[], Any], repeats: int) -> tuple[Any, float, float]:
    """``call()``'s last result, the median and the minimum wall time over ``repeats`` calls."""
    times, out = [], None
    for _ in range(max(1, int(repeats))):
        start = time.perf_counter()
        out = call()
        times.append(time.perf_counter() - start)
    return out, float(statistics.median(times)), float(min(times))


# --------------------------------------------------------------------------- helpers of reports


def ok_rows(rows: Sequence[Row]) -> list[Row]:
    """The rows of trials that ran to the end."""
    return [r for r in rows if r["status"] == "ok"]


def median(values: Iterable[float]) -> float:
    """Median of the non-NaN values (NaN when there is none)."""
    finite = [v for v in values if not math.isnan(v)]
    return float(statistics.median(finite)) if finite else math.nan


def solver_table(groups: Mapping[str, Mapping[str, Sequence[tuple[bool, float]]]], shift: float,
                 fail_time: float) -> list[list[object]]:
    """Rows ``group, method, n, success %, median time, sgm, sgm / best sgm`` (qpbenchmark's summary).

    ``groups[group][method]`` lists ``(success, time)``; the shifted geometric mean
    ``exp(mean(log(t + s))) − s`` charges a failure ``fail_time``; the median is over successes.
    """
    table: list[list[object]] = []
    for group, methods in groups.items():
        stats = {}
        for method, outcomes in methods.items():
            charged = [t if ok else fail_time for ok, t in outcomes]
            stats[method] = (len(outcomes), float(np.mean([ok for ok, _ in outcomes])),
                             median(t for ok, t in outcomes if ok), shifted_geometric_mean(charged, shift))
        best = min(s[3] for s in stats.values())
        for method, (n, success, med, sgm) in stats.items():
            table.append([group, method, n, f"{100 * success:.0f} %", med, sgm, sgm / best])
    return table


def verdict(ok: bool) -> str:
    """``met`` or ``NOT met``."""
    return "met" if ok else "NOT met"
