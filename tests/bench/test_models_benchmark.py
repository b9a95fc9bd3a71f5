"""The models benchmark runs in quick mode and writes its CSV and markdown report."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def test_bench_models_quick(tmp_path: Path) -> None:
    sys.path.insert(0, str(BENCH))
    import bench_models

    assert bench_models.main(["--quick", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "bench_models.csv", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {r["benchmark"] for r in rows} >= {"riccati_blocks", "riccati_joint", "segments_free"}
    assert all(float(r["per_second"]) > 0 for r in rows)
    assert "machine" in (tmp_path / "bench_models.md").read_text()
