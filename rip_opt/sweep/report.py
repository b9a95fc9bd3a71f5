"""Report helpers of the sweep benchmarks: run header, markdown tables, qpbenchmark's statistics.

``shifted_geometric_mean`` is ``exp(mean(log(t_i + s))) − s``; solver comparisons divide each
method's value by the best method's of the same group (ratio 1 = best), failures charged a fixed
time, as qpbenchmark does.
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

from rip_opt.output_paths import output_folder, write_text, writing
from rip_opt.sweep.errors import SweepError


def cpu_model() -> str:
    """The processor's model name (``/proc/cpuinfo`` on Linux, else ``platform.processor()``)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_header(packages: Iterable[str] = ("numpy", "scipy"),
               extra: Mapping[str, str] | None = None) -> dict[str, str]:
    """Date, machine, OS, Python and the versions of ``packages`` (``not installed`` when missing)."""
    header = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
        "machine": f"{platform.machine()}, {cpu_model()}, {os.cpu_count()} logical cores",
        "os": platform.platform(),
        "python": platform.python_version(),
    }
    for name in packages:
        try:
            header[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            header[name] = "not installed"
    header.update(extra or {})
    return header


def shifted_geometric_mean(values: Sequence[float] | np.ndarray, shift: float) -> float:
    """``exp(mean(log(t + shift))) − shift`` over finite non-negative ``values``."""
    array = np.asarray(values, dtype=float)
    if array.size == 0 or not shift > 0 or np.any(array < 0) or not np.all(np.isfinite(array)):
        raise SweepError("shifted_geometric_mean needs a non-empty list of finite values >= 0 and a shift > 0")
    return float(math.exp(float(np.mean(np.log(array + shift)))) - shift)


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
    """Write long-format rows (one mapping per row, keys among ``columns``) to ``path``; return it."""
    output_folder(path.parent)
    with writing(path, "CSV file"), open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="raise")
        writer.writeheader()
        for row in rows:
            writer.writerow({key: row.get(key, "") for key in columns})
    return path


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "–" if math.isnan(value) else f"{value:.3g}"
    return str(value)


def markdown_table(columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub markdown table; floats with three significant digits, NaN as ``–``."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def write_markdown(path: Path, title: str, header: Mapping[str, str], blocks: Sequence[str]) -> Path:
    """``# title``, the header as a bullet list, then the blocks."""
    output_folder(path.parent)
    parts = [f"# {title}", "", *[f"- **{k}**: {v}" for k, v in header.items()], ""]
    for block in blocks:
        parts += [block, ""]
    return write_text(path, "\n".join(parts), "report")


def as_float(value: str) -> float:
    """A CSV cell as a float (empty → NaN)."""
    return float(value) if value not in ("", None) else math.nan


def as_bool(value: str) -> bool:
    """A CSV cell written from a Python bool."""
    return value == "True"
