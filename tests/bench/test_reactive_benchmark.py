"""The reactive benchmark runs in --quick mode and writes its CSV and markdown."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def test_quick_reactive_benchmark(tmp_path):
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_reactive.py"), "--quick", "--polygons", "1,5",
         "--poses", "10", "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "reactive_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {int(r["n_polygons"]) for r in rows} == {1, 5}
    assert len(rows) == 20
    for r in rows:
        assert float(r["step_s"]) > 0 and r["filter_status"] in ("optimal", "optimal_inaccurate")
    assert "step median" in (tmp_path / "reactive_quick.md").read_text(encoding="utf-8")
