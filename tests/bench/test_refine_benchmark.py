"""The refinement benchmark script runs in --quick mode and writes a consistent CSV and markdown report."""

from __future__ import annotations

import csv
import math
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.mark.slow
def test_quick_refine_benchmark_writes_csv_and_markdown(tmp_path: Path) -> None:
    completed = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_refine.py"), "--quick", "--ablation", "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert completed.returncode == 0, completed.stderr
    with open(tmp_path / "sweep_refine_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert all(row["status"] == "ok" for row in rows)
    hard = [row for row in rows if row["kind"] == "refine_hard"]
    rows = [row for row in rows if row["kind"] == "refine"]
    groups = {row["config_id"].split("/", 1)[1] for row in rows}
    assert {"default", "first_start"} <= groups
    assert {row["config_id"].split("/")[0] for row in rows if row["config_id"].endswith("/default")} == {"F10", "F20"}
    for row in rows:
        tree, returned = float(row["tree_cost"]), float(row["returned_cost"])
        # the plan refine returns is never worse than the tree's on the exact paper cost
        assert returned <= tree
        if row["outcome"] == "accepted":
            assert float(row["returned_final_det"]) <= 1e-3
            assert int(row["returned_horizon"]) <= int(row["tree_horizon"])
            # no path of moves <= step reaches the sensing range before the straight-run bound
            assert int(row["returned_horizon"]) >= int(row["steps_bound"])
        else:
            assert returned == tree
    # the first start alone never beats the default (which also tries the second start)
    default = {(r["config_id"].split("/")[0], r["seed"]): r for r in rows if r["config_id"].endswith("/default")}
    for r in (r for r in rows if r["config_id"].endswith("/first_start")):
        assert float(default[(r["config_id"].split("/")[0], r["seed"])]["returned_cost"]) <= float(r["returned_cost"])
    text = (tmp_path / "sweep_refine_quick.md").read_text(encoding="utf-8")
    assert "| F nominal |" in text and "casadi" in text and "target" in text and "second start off" in text
    # the pooled median reduction of the report, recomputed from the CSV
    ok = [r for r in default.values() if r["tree_status"] == "success"]
    pooled = statistics.median(1 - float(r["returned_cost"]) / float(r["tree_cost"]) for r in ok)
    assert f"All horizons: median reduction {100 * pooled:.1f} %" in text
    # hard instances: the bound is below both costs, the gaps are the costs over the bound
    assert len(hard) == 3
    for row in hard:
        bound, tree, returned = float(row["lower_bound"]), float(row["tree_cost"]), float(row["returned_cost"])
        assert 0 < bound <= tree * (1 + 1e-9) and bound <= returned * (1 + 1e-6) and returned <= tree
        assert math.isclose(float(row["refined_gap"]), returned / bound, rel_tol=1e-12)
        assert math.isclose(float(row["tree_gap"]), tree / bound, rel_tol=1e-12)
    worst = max(float(row["refined_gap"]) for row in hard)
    assert f"worst {worst:.4f} (target ≤ 1.05" in text
