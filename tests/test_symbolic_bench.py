"""The LTL benchmark runs in quick mode, writes its CSV and report, and meets the size targets."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def test_bench_ltl_quick(tmp_path: Path) -> None:
    sys.path.insert(0, str(BENCH))
    import bench_ltl

    status = bench_ltl.main(["--quick", "--repeats", "1", "--out", str(tmp_path)])
    with open(tmp_path / "sweep_ltl_quick.csv", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    translate_rows = {r["config_id"]: r for r in rows if r["method"] == "translate"}
    assert {"sequencing-4", "coverage-3", "recurrence-3", "pick-and-place-4", "patrolling-3"} <= set(translate_rows)
    for name, row in translate_rows.items():
        if name in bench_ltl.study.LTL2BA_STATES:
            assert int(row["states"]) <= bench_ltl.study.LTL2BA_STATES[name], row
    assert int(translate_rows["pick-and-place-3"]["states"]) <= 40
    assert any(r["method"] == "controller_first_plan" for r in rows)
    assert "machine" in (tmp_path / "sweep_ltl_quick.md").read_text()
    assert status == 0
