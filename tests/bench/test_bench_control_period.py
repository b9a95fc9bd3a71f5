"""The control-period benchmark runs in --quick mode and writes its CSV, markdown and figure; the
incremental map it times equals the full rebuild."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def test_quick_control_period_benchmark(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_control_period.py"), "--quick", "--polygons", "5,10",
         "--rounds", "2", "--poses", "5", "--missions", "0", "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "control_period_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {int(r["n_polygons"]) for r in rows} == {5, 10}
    assert {r["method"] for r in rows} == {"full_unculled", "full", "incremental", "step"}
    assert all(float(r["time_s"]) > 0 for r in rows)
    assert all(float(r["max_abs_diff"]) <= 1e-9 for r in rows if r["method"] == "incremental")
    assert "update median" in (tmp_path / "control_period_quick.md").read_text(encoding="utf-8")
    assert (tmp_path / "control_period_quick.png").stat().st_size > 0


@pytest.mark.slow
def test_quick_control_period_benchmark_with_a_mission(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_control_period.py"), "--quick", "--polygons", "5",
         "--rounds", "1", "--poses", "2", "--unculled-rounds", "0", "--missions", "1", "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=600, check=False,
    )
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "control_period_quick_missions.csv", newline="", encoding="utf-8") as handle:
        (row,) = list(csv.DictReader(handle))
    assert row["success"] == "True", row["status"]
    assert int(row["periods"]) > 100 and int(row["pauses"]) >= 1
    assert 0 < float(row["cpu_p50_ms"]) <= float(row["cpu_max_ms"])
    assert float(row["real_time_factor"]) > 0
    assert "informative planning" in row["pauses_by_kind"]
    assert "wall p99 (ms)" in (tmp_path / "control_period_quick.md").read_text(encoding="utf-8")


def test_bad_arguments_are_refused() -> None:
    sys.path.insert(0, str(BENCHMARKS))
    import bench_control_period

    with pytest.raises(SystemExit):
        bench_control_period.main(["--rounds", "0"])
    with pytest.raises(SystemExit):
        bench_control_period.main(["--missions", "-1"])
