"""``rip-opt plan`` prints the plan's figures and draws it; the planner benchmark runs in quick mode."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

from rip_opt.cli import main

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def test_plan_command_prints_and_draws(tmp_path: Path, capsys) -> None:
    out = tmp_path / "plan.png"
    assert main(["plan", "front", "--object", "m1", "-o", str(out), "--iterations", "300"]) == 0
    text = capsys.readouterr().out
    assert "success" in text and "cost J" in text and "det Σ_i at the end" in text and "first feasible" in text
    assert out.stat().st_size > 10_000


def test_plan_command_unknown_object_is_an_error(capsys) -> None:
    assert main(["plan", "front", "--object", "zz"]) == 2  # bad input
    assert "unknown object" in capsys.readouterr().err


def test_bench_planner_quick(tmp_path: Path) -> None:
    sys.path.insert(0, str(BENCH))
    import bench_planner

    assert bench_planner.main(["--quick", "--out", str(tmp_path)]) == 0
    with open(tmp_path / "sweep_planner_quick.csv", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {r["config_id"].split("/")[0] for r in rows} >= {"front", "gap", "scaling"}
    gaps = [float(r["cost_ratio"]) for r in rows if r["kind"] == "planner_gap"]
    assert gaps and min(gaps) >= 1.0 - 1e-9
    # the hard instances: certified gaps J / LB of the default plans (never below 1: the bound is below every
    # plan), and the report's table with the bound and plan times
    hard = [r for r in rows if r["kind"] == "planner_hard"]
    assert len(hard) >= 4
    assert min(float(r[k]) for r in hard for k in ("tree_gap", "final_gap")) >= 1.0 - 1e-9
    assert all(float(r["final_gap"]) <= float(r["tree_gap"]) + 1e-12 for r in hard)
    report = (tmp_path / "sweep_planner_quick.md").read_text()
    assert "machine" in report
    assert "worst bound time [s]" in report and "worst plan time [s]" in report
