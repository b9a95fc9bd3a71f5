"""Shared helpers of the benchmark scripts: run header, long-format CSV, markdown tables, statistics.

Import it from a script in benchmarks/ after putting that folder on ``sys.path``::

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _report import ...

Tests import it the same way (``sys.path`` insertion of benchmarks/).  It needs only the standard
library and numpy.
"""

from __future__ import annotations

import csv
import datetime as _dt
import importlib.metadata
import math
import os
import platform
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

RESULTS_DIR = Path(__file__).resolve().parent / "results"
"""Default output folder (benchmarks/results/, gitignored)."""


def cpu_model() -> str:
    """The processor's model name (from /proc/cpuinfo on Linux, else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def package_versions(names: Iterable[str]) -> dict[str, str]:
    """Installed distribution versions, ``"not installed"`` for missing ones."""
    versions = {}
    for name in names:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def run_header(packages: Iterable[str] = ("numpy", "scipy")) -> dict[str, str]:
    """Machine, versions and date of a benchmark run, as ordered key/value strings."""
    header = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "machine": f"{platform.machine()}, {cpu_model()}, {os.cpu_count()} logical cores",
        "os": platform.platform(),
        "python": platform.python_version(),
    }
    for name, version in package_versions(packages).items():
        header[name] = version
    return header


def shifted_geometric_mean(values: Sequence[float] | np.ndarray, shift: float) -> float:
    """``exp(mean(log(t_i + shift))) − shift`` (qpbenchmark's summary of solve times).

    The shift keeps a few tiny times from dominating the product; use one of the order of the times
    that matter (the CBF benchmark uses 1e-4 s).  Raises ValueError on an empty or negative input.
    """
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        raise ValueError("shifted_geometric_mean needs at least one value")
    if not shift > 0 or np.any(array < 0) or not np.all(np.isfinite(array)):
        raise ValueError("shifted_geometric_mean needs finite values >= 0 and a shift > 0")
    return float(math.exp(float(np.mean(np.log(array + shift)))) - shift)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
    """Write long-format rows (one dict per row, keys = ``columns``) to ``path``; return it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="raise")
        writer.writeheader()
        for row in rows:
            writer.writerow({key: row.get(key, "") for key in columns})
    return path


def _cell(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.3g}"
    return str(value)


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub markdown table; floats are printed with three significant digits."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(value) for value in row) + " |" for row in rows]
    return "\n".join(lines)


def write_markdown(path: Path, title: str, header: Mapping[str, str], body: Sequence[str]) -> Path:
    """Write ``# title``, the run header as a bullet list, then each body block; return the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    parts = [f"# {title}", "", *[f"- **{key}**: {value}" for key, value in header.items()], ""]
    for block in body:
        parts += [block, ""]
    path.write_text("\n".join(parts), encoding="utf-8")
    return path
