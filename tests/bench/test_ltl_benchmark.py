"""The LTL benchmark runs in quick mode, writes its CSV and report, and meets the size targets."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def test_bench_ltl_quick(tmp_path: Path) -> None:
    sys.path.insert(0, str(BENCH))
    import bench_ltl

    # the median of three repeats: one translation timed once can meet a pause of the machine (0.21 s seen
    # for pick-and-place-3 against its 0.2 s target while another test process ran, 0.03 s for pick-and-place-4)
    status = bench_ltl.main(["--quick", "--repeats", "3", "--out", str(tmp_path)])
    with open(tmp_path / "sweep_ltl_quick.csv", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    translate_rows = {r["config_id"]: r for r in rows if r["method"] == "translate"}
    assert {"sequencing-4", "coverage-3", "recurrence-3", "pick-and-place-4", "patrolling-3"} <= set(translate_rows)
    for name, row in translate_rows.items():
        if name in bench_ltl.study.LTL2BA_STATES:
            assert int(row["states"]) <= bench_ltl.study.LTL2BA_STATES[name], row
    assert int(translate_rows["pick-and-place-3"]["states"]) <= 40
    assert any(r["method"] == "controller_first_plan" for r in rows)
    scale = [r for r in rows if r["kind"] == "ltl_scale"]
    assert {r["config_id"] for r in scale} >= {f"{f}-{n}-auto" for f in ("pick-and-place", "rotate", "mixed",
                                                                          "coverage") for n in (2, 4, 10, 20)}
    for row in scale:  # every object needs exactly its grasp and its release (no last release for coverage)
        n = int(row["config_id"].split("-")[-2])
        assert int(row["plan_actions"]) == (2 * n - 1 if row["config_id"].startswith("coverage") else 2 * n), row
    ten = [r for r in scale if r["config_id"].endswith("-10-auto")]
    assert ten and all(r["method"] == "lazy" and float(r["wall_first_action_s"]) <= 1.0
                       and float(r["peak_mb"]) <= 300 for r in ten)
    assert "machine" in (tmp_path / "sweep_ltl_quick.md").read_text()
    assert status == 0
