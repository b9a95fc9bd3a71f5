"""Sweep engine: determinism across execution modes, resume, failure rows, file format, bad input."""

from __future__ import annotations

import csv
import pickle
from pathlib import Path

import pytest

from rip_opt.errors import RipOptError
from rip_opt.sweep import SweepError, TrialConfig, deterministic_columns, read_rows, run_sweep, run_trial
from rip_opt.sweep.studies import cbf_qp as cbf_study
from rip_opt.symbolic import translate


def _ltl_configs() -> list[TrialConfig]:
    return [TrialConfig.of("ltl", "seq3", family="sequencing", size=3),
            TrialConfig.of("ltl", "cov2", formula="F a & F b")]


def _cbf_configs() -> list[TrialConfig]:
    return [TrialConfig.of("cbf_qp", f"{m}-k{k}", method=m, n_barriers=k, repeats=1)
            for k in (1, 4) for m in (cbf_study.REFERENCE_METHOD, cbf_study.FAST_METHOD)]


def _stable(path: Path) -> list[dict[str, str]]:
    return [deterministic_columns(row) for row in read_rows(path)]


@pytest.mark.slow
def test_serial_and_two_jobs_give_the_same_rows(tmp_path: Path) -> None:
    configs = _ltl_configs() + _cbf_configs()
    serial = run_sweep(configs, range(3), tmp_path / "serial.csv", progress=False)
    parallel = run_sweep(configs, range(3), tmp_path / "jobs2.csv", jobs=2, progress=False)
    assert serial.total == parallel.total == 18 and serial.failed == parallel.failed == 0
    rows = _stable(tmp_path / "serial.csv")
    assert rows == _stable(tmp_path / "jobs2.csv")
    assert len({(r["kind"], r["config_id"], r["seed"]) for r in rows}) == 18
    # the timing columns exist and are positive (they are what may differ between runs)
    assert all(float(r["wall_solve_median_s"]) > 0 for r in read_rows(tmp_path / "serial.csv") if r["kind"] == "cbf_qp")


def test_rows_agree_with_independent_references(tmp_path: Path) -> None:
    """LTL rows match a direct translation; the fast path matches cvxpy-Clarabel (a second solver)."""
    run_sweep(_ltl_configs() + _cbf_configs(), [0, 1, 2], tmp_path / "r.csv", progress=False)
    rows = read_rows(tmp_path / "r.csv")
    for row in (r for r in rows if r["kind"] == "ltl"):
        automaton = translate(row["formula"])
        assert int(row["states"]) == automaton.n_states and int(row["edges"]) == automaton.n_edges
    cbf = {(r["n_barriers"], r["method"], r["seed"]): r for r in rows if r["kind"] == "cbf_qp"}
    for (k, method, seed), row in cbf.items():
        if method == cbf_study.FAST_METHOD:
            ref = cbf[(k, cbf_study.REFERENCE_METHOD, seed)]
            assert row["success"] == ref["success"] == "True"
            assert abs(float(row["v"]) - float(ref["v"])) < 1e-5
            assert abs(float(row["omega"]) - float(ref["omega"])) < 1e-5


def test_resume_skips_finished_trials_and_rerun_replaces_them(tmp_path: Path) -> None:
    out = tmp_path / "resume.csv"
    first = run_sweep(_ltl_configs(), [0, 1], out, progress=False)
    assert (first.ran, first.skipped) == (4, 0)
    before = read_rows(out)
    second = run_sweep(_ltl_configs(), [0, 1, 2], out, progress=False)
    assert (second.total, second.ran, second.skipped) == (6, 2, 4)
    after = read_rows(out)
    assert after[:4] == before  # finished rows are left untouched, timings included
    assert sorted((r["config_id"], r["seed"]) for r in after) == sorted(
        (c, s) for c in ("seq3", "cov2") for s in ("0", "1", "2"))
    third = run_sweep(_ltl_configs(), [0, 1, 2], out, progress=False)
    assert (third.ran, third.skipped) == (0, 6)
    again = run_sweep(_ltl_configs(), [1], out, rerun=True, progress=False)
    assert (again.ran, again.skipped) == (2, 0)
    final = read_rows(out)
    assert len(final) == 6 and len({(r["config_id"], r["seed"]) for r in final}) == 6


def test_a_trial_that_raises_is_a_failed_row_and_the_sweep_goes_on(tmp_path: Path) -> None:
    configs = [TrialConfig.of("ltl", "broken", formula="F (a &"), *_ltl_configs(),
               TrialConfig.of("cbf_qp", "bad-method", method="no-such-solver", n_barriers=1)]
    summary = run_sweep(configs, [0, 1], tmp_path / "f.csv", progress=False)
    assert (summary.total, summary.failed) == (8, 4)
    rows = read_rows(tmp_path / "f.csv")
    broken = [r for r in rows if r["config_id"] == "broken"]
    assert all(r["status"] == "failed" and r["error"].startswith("LTLSyntaxError") for r in broken)
    bad = [r for r in rows if r["config_id"] == "bad-method"]
    assert all(r["status"] == "failed" and "no-such-solver" in r["error"] for r in bad)
    assert all(r["status"] == "ok" and r["error"] == "" for r in rows if r["config_id"] in ("seq3", "cov2"))
    # failed rows are finished trials too: a resume does not retry them
    assert run_sweep(configs, [0, 1], tmp_path / "f.csv", progress=False).ran == 0


def test_rows_of_different_kinds_share_one_file_with_the_union_of_columns(tmp_path: Path) -> None:
    out = tmp_path / "mixed.csv"
    run_sweep(_ltl_configs(), [0], out, progress=False)
    run_sweep(_cbf_configs()[:1], [0], out, progress=False)
    with open(out, newline="", encoding="utf-8") as handle:
        header = next(csv.reader(handle))
    assert header[:5] == ["kind", "config_id", "seed", "status", "error"]
    assert {"states", "lasso_accepted", "v", "omega", "wall_solve_median_s"} <= set(header)
    rows = read_rows(out)
    assert [r["kind"] for r in rows] == ["ltl", "ltl", "cbf_qp"]
    assert rows[0]["v"] == "" and rows[2]["states"] == ""


def test_inputs_and_outputs_pickle() -> None:
    config = TrialConfig.of("ltl", "seq3", family="sequencing", size=3)
    result = run_trial(config, 5)
    assert pickle.loads(pickle.dumps(config)) == config
    assert pickle.loads(pickle.dumps(result)) == result
    assert config.params == {"family": "sequencing", "size": 3}


@pytest.mark.parametrize("call", [
    lambda p: run_sweep(_ltl_configs(), [0], p, jobs=0, progress=False),
    lambda p: run_sweep([TrialConfig.of("nope", "x")], [0], p, progress=False),
    lambda p: run_sweep(_ltl_configs(), [0, 0], p, progress=False),
    lambda p: run_sweep(_ltl_configs() * 2, [0], p, progress=False),
    lambda p: TrialConfig.of("ltl", "x", formula=object()),
    lambda p: TrialConfig.of("ltl", "x", tol=float("nan")),
])
def test_bad_input_raises_our_error(tmp_path: Path, call) -> None:
    with pytest.raises(SweepError) as info:
        call(tmp_path / "x.csv")
    assert isinstance(info.value, RipOptError) and str(info.value)


def test_an_unrelated_csv_is_not_overwritten(tmp_path: Path) -> None:
    out = tmp_path / "other.csv"
    out.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(SweepError, match="not a sweep result file"):
        run_sweep(_ltl_configs(), [0], out, progress=False)
    assert out.read_text(encoding="utf-8") == "a,b\n1,2\n"


def test_progress_bar_counts_over_the_known_total(tmp_path: Path, capsys) -> None:
    out = tmp_path / "p.csv"
    run_sweep(_ltl_configs(), [0], out, progress=True)
    assert "2/2" in capsys.readouterr().err
    run_sweep(_ltl_configs(), [0, 1, 2], out, progress=True)  # resumed: starts at 2 of 6
    err = capsys.readouterr().err
    assert "2/6" in err and "6/6" in err
