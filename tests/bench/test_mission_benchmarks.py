"""Quick modes of the mission benchmarks (issues 11 and 14): the scripts run, and their headline figures
agree with a recomputation from the CSV rows and, for soundness, with the lasso semantics of the test
oracle applied to each row's word."""

from __future__ import annotations

import csv
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from test_symbolic_oracle import holds

from rip_opt.symbolic.parser import parse_ltl

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def _main(name: str) -> Callable[[list[str]], int]:
    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(BENCH))
    main: Callable[[list[str]], int] = module.main
    return main


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _letters(word: str) -> list[frozenset[str]]:
    """Parse the CSV's word (``{grasp(m1)} ∅ {release(m1, l1)}``) back into letters."""
    letters: list[frozenset[str]] = []
    rest = word.strip()
    while rest:
        if rest.startswith("∅"):
            letters.append(frozenset())
            rest = rest[1:].strip()
            continue
        end = rest.index("}")
        letters.append(frozenset({rest[1:end]}))
        rest = rest[end + 1:].strip()
    return letters


@pytest.mark.slow
def test_bench_missions_quick(tmp_path: Path) -> None:
    assert _main("bench_missions")(["--quick", "--out-dir", str(tmp_path)]) == 0
    rows = [r for r in _rows(tmp_path / "sweep_missions_quick.csv") if r["status"] == "ok"]
    assert rows
    assert not any(r["collision"] == "True" for r in rows)
    assert not any(r["false_success"] == "True" for r in rows)
    assert all(float(r["trace_clearance"]) >= 0.0 for r in rows)
    assert "collisions 0" in (tmp_path / "sweep_missions_quick.md").read_text(encoding="utf-8")


@pytest.mark.slow
def test_bench_soundness_quick(tmp_path: Path) -> None:
    # the missions half (the hard informative instances have their own test: tests/informative)
    assert _main("bench_soundness")(["--quick", "--missions-only", "--out-dir", str(tmp_path)]) == 0
    rows = _rows(tmp_path / "sweep_soundness_quick.csv")
    assert rows and all(r["status"] == "ok" for r in rows)
    assert {r["feasible"] for r in rows} == {"True", "False"}  # the doorway family is feasible by construction
    assert "Failures on feasible tasks" in (tmp_path / "sweep_soundness_quick.md").read_text(encoding="utf-8")
    for r in rows:
        if r["success"] == "True":
            assert holds(parse_ltl(r["task"]), _letters(r["word"]), [frozenset()]), r
        assert r["false_success"] == "False"


@pytest.mark.slow
def test_bench_import_quick_ratio_is_recomputed_from_its_rows(tmp_path: Path) -> None:
    assert _main("bench_import")(["--quick", "--rounds", "2", "--out-dir", str(tmp_path)]) == 0
    rows = _rows(tmp_path / "import_quick.csv")
    assert {r["statement"] for r in rows} == {"import rip_opt.sim", "import cvxpy", "import numpy",
                                             "import rip_opt.sim.runner"}
    by = {(r["statement"], int(r["round"])): float(r["import_s"]) for r in rows}
    ratios = sorted(by[("import rip_opt.sim", k)] / by[("import cvxpy", k)] for k in (0, 1))
    markdown = (tmp_path / "import_quick.md").read_text(encoding="utf-8")
    assert f"{(ratios[0] + ratios[1]) / 2:.3f}" in markdown  # the median of two rounds


@pytest.mark.slow
def test_bench_mission_speed_quick_factor_is_recomputed_from_its_rows(tmp_path: Path) -> None:
    assert _main("bench_mission_speed")(["--quick", "--out-dir", str(tmp_path)]) == 0
    (row,) = _rows(tmp_path / "mission_speed_quick.csv")
    assert row["scenario"] == "front" and row["status"] == "success"
    factor = float(row["sim_s"]) / float(row["wall_s"])
    markdown = (tmp_path / "mission_speed_quick.md").read_text(encoding="utf-8")
    assert f"median {factor:.1f}× real time on wall clock" in markdown


@pytest.mark.slow
def test_bench_worlds_quick_runs_each_mission_in_both_worlds(tmp_path: Path) -> None:
    pytest.importorskip("irsim")
    assert _main("bench_worlds")(["--quick", "--out-dir", str(tmp_path)]) == 0
    rows = _rows(tmp_path / "worlds_quick.csv")
    assert sorted((r["mission"], r["world"]) for r in rows) == [("0", "irsim"), ("0", "sim"), ("1", "irsim"),
                                                                 ("1", "sim")]
    assert all(r["collision"] == "False" and r["false_success"] == "False" for r in rows)
    markdown = (tmp_path / "worlds_quick.md").read_text(encoding="utf-8")
    assert "| irsim | 2 |" in markdown and "| sim | 2 |" in markdown


@pytest.mark.slow
def test_hard_informative_study_on_two_instances_is_consistent() -> None:
    """The second half of bench_soundness (benchmarks/_hard_informative.py) on two instances: the default
    plan's cost over the best of default and strong is ≥ 1 (the best includes it) and every certified gap
    is ≥ 1 (a cost is never below its lower bound)."""
    sys.path.insert(0, str(BENCH))
    try:
        from _hard_informative import hard_study
    finally:
        sys.path.remove(str(BENCH))
    rows, summary = hard_study(True, n_instances=2, refine=False)
    assert summary["instances"] == 2.0 and rows
    assert summary["median_cost_over_best"] >= 1.0 - 1e-12
    assert summary["median_certified_gap_tree"] >= 1.0 - 1e-9
    assert summary["worst_certified_gap_tree"] >= summary["median_certified_gap_tree"]
