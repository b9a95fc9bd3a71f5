"""Command-line input checks: study option names, output folders, the planning disk of ``rip-opt plan``,
folders given as scenarios, action atoms with non-identifier names, an empty ``--task``."""

from __future__ import annotations

import dataclasses
import re
import textwrap
from pathlib import Path

import pytest

from rip_opt.cli import main
from rip_opt.errors import OutputError
from rip_opt.sweep import SweepError

# A wall with a door of width ``door`` (m) between the start and the object; robot radius 0.25.
DOOR_TOML = """
name = "door"
[workspace]
boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "wall_s"
vertices = [[5.0, 0.0], [5.2, 0.0], [5.2, {low}], [5.0, {low}]]
[[workspace.obstacles]]
name = "wall_n"
vertices = [[5.0, {high}], [5.2, {high}], [5.2, 6.0], [5.0, 6.0]]
[[regions]]
name = "home"
vertices = [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5], [0.5, 1.5]]
[[objects]]
name = "can"
radius = 0.15
position = [9.84, 3.0]
prior_mean = [9.7, 3.1]
prior_cov = [[0.05, 0.0], [0.0, 0.05]]
[robot]
start = [2.0, 3.0, 0.0]
radius = 0.25
v_max = 0.5
omega_max = 1.5
sensing_range = 3.0
[task]
ltl = "F(grasp(can) & F release(can, home))"
{controller}
"""


def _door(tmp_path: Path, door: float, field_margin: float | None = None) -> Path:
    controller = "" if field_margin is None else f"[controller]\nfield_margin = {field_margin}\n"
    text = DOOR_TOML.format(low=3.0 - door / 2, high=3.0 + door / 2, controller=controller)
    path = tmp_path / f"door_{door}_{field_margin}.toml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# --------------------------------------------------------------------------- 1. names in study options


def test_bench_rejects_an_unknown_family_before_any_trial(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rip_opt.world import builtin_scenarios

    out = tmp_path / "bench"
    code = main(["bench", "missions", "--quick", "--families", "front,nosuch", "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "unknown family 'nosuch'" in err
    for name in builtin_scenarios():  # the known ones are listed
        assert name in err
    assert not out.exists()  # nothing ran, nothing was written


def test_bench_script_rejects_an_unknown_family(capsys: pytest.CaptureFixture[str]) -> None:
    from rip_opt.sweep.suites import script_main

    with pytest.raises(SystemExit) as exit_info:
        script_main("missions", None, ["--quick", "--families", "nosuch"])
    assert exit_info.value.code == 2
    assert "unknown family 'nosuch'" in capsys.readouterr().err


def test_a_family_may_be_an_existing_toml_file_but_not_a_missing_one(tmp_path: Path) -> None:
    from rip_opt.sweep.studies import STUDIES

    option = next(o for o in STUDIES["missions"].options if o.name == "families")
    scenario = _door(tmp_path, 1.2)
    option.check([str(scenario), "front"])  # accepted
    option.check(f"{scenario}, front")  # comma-separated text too
    with pytest.raises(SweepError, match=r"unknown family '.*missing\.toml'"):
        option.check([str(tmp_path / "missing.toml")])
    with pytest.raises(SweepError, match="unknown family 'Front'"):  # names are exact
        option.check(["Front"])


# --------------------------------------------------------------------------- 2. output folders of bench / sweep


def test_bench_output_folder_that_cannot_exist_is_bad_input(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    code = main(["bench", "ltl", "--quick", "--out", str(blocker / "x"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert "internal error" not in err
    assert re.search(r"cannot create the output folder .*a_file/x", err)


def test_bench_output_folder_that_is_a_file_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    assert main(["bench", "ltl", "--quick", "--out", str(blocker), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "internal error" not in err and "a_file" in err


def test_bench_result_file_that_is_a_folder_is_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "sweep_ltl_quick.csv").mkdir()
    assert main(["bench", "ltl", "--quick", "--out", str(tmp_path), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "internal error" not in err and "sweep_ltl_quick.csv" in err and "is a folder" in err


def test_sweep_library_writers_raise_output_error(tmp_path: Path) -> None:
    from rip_opt.sweep.report import write_csv, write_markdown
    from rip_opt.sweep.results_file import ResultFile

    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(OutputError):
        ResultFile(blocker / "rows.csv")
    with pytest.raises(OutputError):
        write_markdown(blocker / "r.md", "t", {}, [])
    with pytest.raises(OutputError):
        write_csv(blocker / "r.csv", [], ["a"])
    with pytest.raises(OutputError):
        write_markdown(tmp_path, "t", {}, [])  # the report path is a folder


def test_bench_script_reports_a_bad_output_folder_as_usage_error(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from rip_opt.sweep.suites import script_main

    blocker = tmp_path / "a_file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(SystemExit) as exit_info:
        script_main("ltl", None, ["--quick", "--out-dir", str(blocker / "x")])
    assert exit_info.value.code == 2
    assert "cannot create the output folder" in capsys.readouterr().err


# --------------------------------------------------------------------------- 3. the planning disk of rip-opt plan


def test_plan_radius_is_the_runners(tmp_path: Path) -> None:
    """``rip-opt plan`` plans for the disk the mission's runner plans for, whatever the field margin."""
    from rip_opt.commands.plan import mission_planner
    from rip_opt.sim.runner import MissionRunner
    from rip_opt.world import load_scenario

    for margin in (None, 0.0, 0.05, 0.3):
        scenario = load_scenario(_door(tmp_path, 1.2, margin))
        runner = MissionRunner(scenario, seed=0)
        expected = scenario.robot.radius + (0.1 if margin is None else margin)  # ControllerParams default 0.1
        assert scenario.planning_radius == pytest.approx(expected)
        assert runner.agent.plan_radius == pytest.approx(expected)
        assert mission_planner(scenario).robot_radius == pytest.approx(expected)
    front = load_scenario("front")
    assert front.planning_radius == pytest.approx(MissionRunner(front).agent.plan_radius)


def _plan(tmp_path: Path, door: float, margin: float | None,
          capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    code = main(["plan", str(_door(tmp_path, door, margin)), "--object", "can"])
    return code, capsys.readouterr().out


def test_plan_fails_where_the_field_disk_does_not_pass_the_door(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    """Analytic case: the 0.7 m door admits the robot's 0.5 m body, not the field's 0.7 m disk (r + 0.1)."""
    code, out = _plan(tmp_path, 0.7, None, capsys)
    assert code == 1
    assert "not_localisable" in out
    assert "radius 0.35 m = robot radius 0.25 + controller field_margin 0.1" in out
    # A smaller margin (disk 0.6 m) fits through the same door, and a wider door fits the default disk.
    code, out = _plan(tmp_path, 0.7, 0.05, capsys)
    assert code == 0 and "radius 0.3 m" in out
    code, out = _plan(tmp_path, 1.0, None, capsys)
    assert code == 0 and "success" in out


def test_plan_and_mission_agree_at_the_start(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The mission on the 0.7 m door fails its first plan for the same reason ``rip-opt plan`` gives."""
    from rip_opt.sim import run_mission
    from rip_opt.world import load_scenario

    scenario = load_scenario(_door(tmp_path, 0.7))
    result = run_mission(dataclasses.replace(scenario, mission=dataclasses.replace(scenario.mission,
                                                                                   time_limit=30.0)), seed=0)
    assert not result.success
    assert "not_localisable" in result.reason or "not localisable" in result.reason
    code, _ = _plan(tmp_path, 0.7, None, capsys)
    assert code == 1


# --------------------------------------------------------------------------- 4. a folder given as a scenario


@pytest.mark.parametrize("command", [["plan", "{d}", "--object", "a"], ["show", "{d}"], ["run", "{d}", "--out", "{o}"]])
def test_a_folder_is_not_a_scenario_file(tmp_path: Path, command: list[str],
                                         capsys: pytest.CaptureFixture[str]) -> None:
    args = [part.format(d=tmp_path, o=tmp_path / "out") for part in command]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "is a folder, not a scenario file" in err
    assert "does not exist" not in err


# --------------------------------------------------------------------------- 5. action atoms with bad names


@pytest.mark.parametrize("formula", ["F(grasp(é) & F release(é, r))", "F release(a, rég)", "G !grasp(ça)"])
def test_action_atoms_need_identifier_names(formula: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", formula]) == 2
    err = capsys.readouterr().err
    assert "must be identifiers [A-Za-z_][A-Za-z0-9_]*" in err
    assert "needs action atoms only" not in err


def test_identifier_names_and_non_action_atoms_are_unchanged(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["ltl", "F(grasp(a_1) & F release(a_1, r))"]) == 0
    assert "plan prefix: grasp(a_1), release(a_1, r)" in capsys.readouterr().out
    assert main(["ltl", "F p & G q"]) == 0
    assert "not a task" in capsys.readouterr().out


# --------------------------------------------------------------------------- 6. an empty --task


@pytest.mark.parametrize("task", ["", "   "])
def test_an_empty_task_is_bad_input(tmp_path: Path, task: str, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["run", "front", "--task", task, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--task is empty" in err
    assert not out.exists()  # refused before any work
