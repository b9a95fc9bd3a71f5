"""The growth benchmark (issue 30) runs in --quick mode: a table row per series and count with finite positive
times, every mission and plan accounted for, the log-log slopes in the markdown and the figure written."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _bench() -> ModuleType:
    sys.path.insert(0, str(BENCHMARKS))
    import bench_growth

    return bench_growth


@pytest.mark.slow
def test_quick_growth_benchmark(tmp_path: Path) -> None:
    # the quick mode with the smallest counts that still give two points per log-log slope
    counts = ["--polygons", "5,10", "--objects", "1,2", "--obstacles", "5,10"]
    assert _bench().main(["--quick", *counts, "--out-dir", str(tmp_path)]) == 0
    with open(tmp_path / "growth_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert [(r["series"], int(r["n"])) for r in rows] == [
        ("planner", 5), ("planner", 10), ("polygons", 5), ("polygons", 10), ("objects", 1), ("objects", 2)]
    timed = {"planner": ["first_plan_median_ms"],
             "polygons": ["step_median_ms", "step_p99_ms", "step_cpu_p99_ms", "wall_per_sim_ms"],
             "objects": ["step_median_ms", "step_p99_ms", "step_cpu_p99_ms", "wall_per_sim_ms"]}
    for r in rows:
        for column in timed[r["series"]]:
            value = float(r[column])
            assert math.isfinite(value) and value > 0, (r["series"], r["n"], column)
        if r["series"] == "planner":
            assert int(r["plans_ok"]) == int(r["plans"]) == 3
        else:
            assert int(r["missions_ok"]) == int(r["missions"]) == 1
    with open(tmp_path / "growth_quick_runs.csv", newline="", encoding="utf-8") as handle:
        runs = list(csv.DictReader(handle))
    assert sum(r["kind"] == "step" for r in runs) == 2 * 4 * 30  # two rounds of 30 poses, four counts
    assert all(r["status"] == "success" for r in runs)
    md = (tmp_path / "growth_quick.md").read_text(encoding="utf-8")
    slopes = md.split("## Log-log slopes", 1)[1]
    for series, quantity in (("sensed polygons", "step median"), ("sensed polygons", "mission wall per simulated s"),
                             ("objects", "step p99"), ("obstacles", "first plan median")):
        line = next(x for x in slopes.splitlines() if x.startswith(f"| {series} | {quantity} |"))
        assert math.isfinite(float(line.split("|")[3]))
    assert (tmp_path / "growth_quick.png").stat().st_size > 0


def test_loglog_slope_and_refused_arguments() -> None:
    bench = _bench()
    assert bench.loglog_slope([10, 50, 100], [2.0, 50.0, 200.0]) == pytest.approx(2.0)
    assert bench.loglog_slope([10, 50, 100], [1.0, float("nan"), 10.0]) == pytest.approx(1.0)
    assert math.isnan(bench.loglog_slope([10, 50], [1.0, float("nan")]))
    with pytest.raises(SystemExit):
        bench.main(["--poses", "0"])
    with pytest.raises(SystemExit):
        bench.main(["--polygons", "200"])
