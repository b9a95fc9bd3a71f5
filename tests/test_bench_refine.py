"""The refinement benchmark runs in --quick mode and writes a consistent CSV and markdown table."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


def test_quick_refine_benchmark_writes_csv_and_markdown(tmp_path: Path) -> None:
    completed = subprocess.run(
        [sys.executable, str(BENCHMARKS / "bench_refine.py"), "--quick", "--out-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert completed.returncode == 0, completed.stderr
    with open(tmp_path / "refine_quick.csv", newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    assert {row["method"] for row in rows} == {"tree", "returned"}
    assert {int(row["horizon_nominal"]) for row in rows} == {10, 20}
    by_key: dict[tuple[str, str], dict[str, dict[str, str]]] = {}
    for row in rows:
        by_key.setdefault((row["horizon_nominal"], row["seed"]), {})[row["method"]] = row
    for pair in by_key.values():
        tree, returned = pair["tree"], pair["returned"]
        # the plan refine returns is never worse than the tree's on the exact paper cost
        assert float(returned["cost"]) <= float(tree["cost"])
        if returned["outcome"] == "accepted":
            assert float(returned["final_det"]) <= 1e-3
            assert int(returned["horizon"]) <= int(tree["horizon"])
        else:
            assert returned["cost"] == tree["cost"]
    text = (tmp_path / "refine_quick.md").read_text(encoding="utf-8")
    assert "| F nominal |" in text and "casadi" in text and "target" in text
