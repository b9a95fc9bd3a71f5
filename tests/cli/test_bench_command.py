"""``rip-opt bench`` suites in quick mode: files written, statistics recomputed independently from the CSV."""

from __future__ import annotations

import csv
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import gmean

from rip_opt.cli import main
from rip_opt.symbolic import translate

BENCH_DIR = Path(__file__).resolve().parents[2] / "benchmarks"


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def _table(markdown: str, first_column: str) -> list[list[str]]:
    """The rows of the markdown table whose header starts with ``first_column`` (up to its last row)."""
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_column} |"))
    out = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        out.append([cell.strip() for cell in line.strip("|").split("|")])
    return out


def _bench(tmp_path: Path, suite: str, *extra: str) -> tuple[list[dict[str, str]], str]:
    assert main(["bench", suite, "--quick", "--out", str(tmp_path), "--no-progress", *extra]) == 0
    stem = "sweep_" + suite.replace("-", "_") + "_quick"
    markdown = (tmp_path / f"{stem}.md").read_text(encoding="utf-8")
    for key in ("**date**", "**machine**", "**python**", "**numpy**", "**casadi**"):
        assert key in markdown
    return _rows(tmp_path / f"{stem}.csv"), markdown


@pytest.mark.slow
def test_ltl_suite_rows_match_direct_translation_and_resume(tmp_path: Path, capsys) -> None:
    rows, markdown = _bench(tmp_path, "ltl")
    assert rows and all(r["status"] == "ok" for r in rows)
    table = {(line[0], line[1]): line for line in _table(markdown, "instance")}
    for row in (r for r in rows if r["kind"] == "ltl"):
        automaton = translate(row["formula"])
        assert (int(row["states"]), int(row["edges"])) == (automaton.n_states, automaton.n_edges)
        assert table[(row["config_id"], "translate")][3:5] == [row["states"], row["edges"]]
    assert {k for k, m in table if m == "controller_first_plan"} == {f"pick-and-place-{k}" for k in range(1, 5)}
    capsys.readouterr()
    assert main(["bench", "ltl", "--quick", "--out", str(tmp_path), "--no-progress"]) == 0
    assert f"{len(rows)} ({len(rows)} resumed from the CSV, 0 failed now)" in capsys.readouterr().out
    assert _rows(tmp_path / "sweep_ltl_quick.csv") == rows


def test_cbf_qp_suite_reports_qpbenchmark_statistics(tmp_path: Path) -> None:
    rows, markdown = _bench(tmp_path, "cbf-qp")
    from rip_opt.sweep.studies import cbf_qp as study

    methods = {r["method"] for r in rows}
    assert {study.REFERENCE_METHOD, study.FAST_METHOD, study.CLOSED_METHOD} <= methods
    assert {"cvxpy-OSQP", "cvxpy-SCS"} <= methods  # installed in the venv
    table = _table(markdown, "group")
    by_group: dict[str, list[list[str]]] = {}
    for line in table:
        by_group.setdefault(line[0], []).append(line)
    assert set(by_group) == {"1 barriers", "4 barriers", "12 barriers"}
    for group, lines in by_group.items():
        ratios = [float(line[6]) for line in lines]
        assert min(ratios) == 1.0  # normalised to the best method of the group
        k = group.split()[0]
        for line in lines:
            mine = [r for r in rows if r["n_barriers"] == k and r["method"] == line[1]
                    and r["solve_status"] != "not_applicable"]
            times = np.array([float(r["wall_solve_median_s"]) if r["success"] == "True" else 1.0 for r in mine])
            sgm = (gmean(times + 1e-4) - 1e-4) * 1e6  # independent formula, in µs
            assert math.isclose(float(line[5]), sgm, rel_tol=5e-3)
            assert line[3] == f"{100 * np.mean([r['success'] == 'True' for r in mine]):.0f} %"
    assert all(line[1] != "closed-form" for g, lines in by_group.items() if g != "1 barriers" for line in lines)
    # every solver converges to Clarabel's input on these problems
    assert all(float(line[7]) < 1e-3 for line in table)


@pytest.mark.slow
def test_refine_and_planner_suites_write_one_row_per_trial(tmp_path: Path) -> None:
    rows, markdown = _bench(tmp_path, "refine")
    grid = [r for r in rows if r["config_id"].count("/") == 3]
    assert len(rows) == (2 + 2 * 2 + 1) * 3  # (default at F10, F20 + tolerances × warm/cold + hard) × seeds
    assert len(grid) == 2 * 2 * 3 and {r["config_id"].split("/")[1] for r in grid} == {"mumps"}
    for line in _table(markdown, "horizon"):
        mine = [r for r in grid if r["config_id"] == f"{line[0]}/{line[1]}" and r["tree_status"] == "success"]
        ok = np.mean([r["ipopt_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level") for r in mine])
        assert line[3] == f"{100 * ok:.0f} %"
    rows, markdown = _bench(tmp_path, "planner")
    assert all(r["status"] == "ok" for r in rows)
    counts = {group: sum(r["config_id"].startswith(group + "/") for r in rows) for group in ("front", "gap", "scaling")}
    assert counts == {"front": 2 * 3, "gap": 2 * 2, "scaling": 9}
    # the tree never beats the brute-force optimum over the same inputs
    assert all(float(r["cost_ratio"]) >= 1.0 - 1e-9 for r in rows if r["kind"] == "planner_gap")
    anytime = [r for r in rows if r["config_id"] == "front/iterations=1000"]
    for r in anytime:  # the anytime curve never rises, and ends at the plan's cost
        curve = [float(r[f"cost_at_{c}"]) for c in (50, 100, 200, 500, 1000)]
        assert curve == sorted(curve, reverse=True) and curve[-1] == pytest.approx(float(r["cost"]))
    assert "## Gap to the brute-force optimum" in markdown


@pytest.mark.slow
def test_missions_benchmark_script_quick(tmp_path: Path) -> None:
    sys.path.insert(0, str(BENCH_DIR))
    try:
        import bench_missions
    finally:
        sys.path.remove(str(BENCH_DIR))
    assert bench_missions.main(["--quick", "--out-dir", str(tmp_path)]) == 0
    rows = _rows(tmp_path / "sweep_missions_quick.csv")
    assert [r["seed"] for r in rows] == ["0", "1"] and all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["scenario"] == f"front-random-{r['seed']}"
        assert int(r["replans"]) == sum(int(r[f"replans_{c}"]) for c in ("uncertainty", "mean_shift",
                                                                            "invalid_waypoint"))
        assert int(r["grasps_in_3sigma"]) <= int(r["grasps_checked"]) <= int(r["grasps"]) <= int(r["actions"])
        assert float(r["path_length"]) > 0 and float(r["sim_time"]) > 0 and float(r["wall_mission_s"]) > 0
    line = _table((tmp_path / "sweep_missions_quick.md").read_text(encoding="utf-8"), "family")[0]
    assert line[0] == "front/random" and line[1] == "2"
    assert float(line[2]) == pytest.approx(np.mean([r["success"] == "True" for r in rows]))
    assert float(line[4]) == pytest.approx(np.mean([int(r["replans"]) for r in rows]), rel=1e-2)


@pytest.mark.parametrize("argv", [["bench", "ltl", "--quick", "--seeds", "0"],
                                  ["bench", "ltl", "--quick", "--families", "front"],
                                  ["bench", "ltl", "--quick", "--jobs", "0"]])
def test_bad_options_exit_with_our_message(tmp_path: Path, argv, capsys) -> None:
    assert main([*argv, "--out", str(tmp_path), "--no-progress"]) == 2  # bad input
    assert re.search(r"rip-opt: error: .+", capsys.readouterr().err)
