"""The CBF-QP benchmark runs in --quick mode and writes its CSV and markdown; the report helpers."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))

from _report import markdown_table, shifted_geometric_mean  # noqa: E402


@pytest.mark.slow
def test_quick_benchmark_writes_csv_and_markdown(tmp_path):
    completed = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_cbf_qp.py"), "--quick", "--seeds", "2", "--repeats", "2",
         "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert completed.returncode == 0, completed.stderr
    with open(tmp_path / "sweep_cbf_qp_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert all(row["status"] == "ok" for row in rows)
    from rip_opt.sweep.studies import cbf_qp as study

    methods = {row["method"] for row in rows}
    assert {study.REFERENCE_METHOD, study.FAST_METHOD, study.CLOSED_METHOD} <= methods
    assert {int(row["n_barriers"]) for row in rows} == {1, 4, 12}
    assert {row["method"] for row in rows if row["n_barriers"] != "1"}.isdisjoint({"closed-form"})
    reference = {(r["n_barriers"], r["seed"]): r for r in rows if r["method"] == study.REFERENCE_METHOD}
    for row in rows:
        if row["method"] in (study.FAST_METHOD, study.CLOSED_METHOD) and row["success"] == "True":
            # both solve the same QP as the cvxpy-Clarabel reference
            ref = reference[(row["n_barriers"], row["seed"])]
            assert abs(float(row["v"]) - float(ref["v"])) < 1e-6
            assert abs(float(row["omega"]) - float(ref["omega"])) < 1e-6
        if row["success"] == "True":
            assert float(row["bound_violation"]) < 1e-6
        assert float(row["wall_solve_median_s"]) > 0
    markdown = (tmp_path / "sweep_cbf_qp_quick.md").read_text(encoding="utf-8")
    for needle in ("cvxpy", "clarabel", "date", "machine", study.FAST_METHOD, "sgm ratio", "Fast path median"):
        assert needle in markdown


def test_shifted_geometric_mean_by_hand():
    assert shifted_geometric_mean([0.3, 0.3, 0.3], shift=1e-4) == pytest.approx(0.3)
    # (1 + 1)(4 + 1) = 10 → sqrt(10) − 1
    assert shifted_geometric_mean([1.0, 4.0], shift=1.0) == pytest.approx(math.sqrt(10.0) - 1.0)
    values = np.array([1e-5, 2e-3, 5e-4])
    assert shifted_geometric_mean(values, 1e-4) <= float(np.mean(values))  # AM-GM on shifted values
    with pytest.raises(ValueError):
        shifted_geometric_mean([], 1e-4)
    with pytest.raises(ValueError):
        shifted_geometric_mean([-1.0], 1e-4)


def test_markdown_table_layout():
    text = markdown_table(["a", "b"], [[1, 0.123456], ["x", math.nan]])
    assert text.splitlines() == ["| a | b |", "|---|---|", "| 1 | 0.123 |", "| x | – |"]
