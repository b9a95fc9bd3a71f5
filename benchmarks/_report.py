"""Report helpers of the benchmark scripts: the package's own (:mod:`rip_opt.sweep.report`) plus the
default results folder.

Import it from a script in benchmarks/ after putting that folder on ``sys.path``::

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from _report import ...
"""

from __future__ import annotations

from pathlib import Path

from rip_opt.sweep.report import (
    cpu_model,
    markdown_table,
    run_header,
    shifted_geometric_mean,
    write_csv,
    write_markdown,
)

RESULTS_DIR = Path(__file__).resolve().parent / "results"
"""Default output folder (benchmarks/results/, gitignored)."""

__all__ = [
    "RESULTS_DIR",
    "cpu_model",
    "markdown_table",
    "run_header",
    "shifted_geometric_mean",
    "write_csv",
    "write_markdown",
]
