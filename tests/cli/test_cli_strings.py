"""What the command line prints for a newcomer's mistakes and questions, read as the user reads it.

References: the built-in scenario names (``rip_opt.builtin_scenarios()``), the scenario's object names,
argparse's convention for usage errors (usage on stderr, exit code 2) and the help texts themselves
(no reStructuredText markup, a description under every subcommand's usage line).
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from rip_opt.cli import EXIT_BAD_INPUT, EXIT_OK, main


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rip_opt", *argv], capture_output=True, text=True, timeout=120,
                          check=False)


def test_a_mistyped_scenario_gets_a_suggestion(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["run", "fornt"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("rip-opt: error: unknown scenario 'fornt' (did you mean front?)")
    assert "warehouse" in err  # the list of names is still there
    assert main(["show", "zzzzzz"]) == EXIT_BAD_INPUT
    assert "did you mean" not in capsys.readouterr().err  # nothing close: no guess


def test_an_unknown_object_prints_names_not_a_python_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "front", "--object", "m9"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.strip() == "rip-opt: error: unknown object 'm9'; the objects of front are m1"
    assert main(["plan", "rearrangement", "--object", "m"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "[" not in err and "'m1'" not in err and "m1, m2, m3" in err


def test_help_texts_have_descriptions_and_no_markup(capsys: pytest.CaptureFixture[str]) -> None:
    for command, words in (("bench", "benchmark suites"), ("list", "List the built-in scenarios"),
                           ("show", "Draw a scenario")):
        with pytest.raises(SystemExit) as info:
            main([command, "--help"])
        assert info.value.code == EXIT_OK
        out = capsys.readouterr().out
        usage, description = out.split("\n\n")[:2]
        assert usage.startswith(f"usage: rip-opt {command}")
        assert words in " ".join(description.split()), out
        assert "``" not in out and ":mod:" not in out


def test_no_command_is_a_usage_error_on_stderr() -> None:
    done = _run()
    assert done.returncode == EXIT_BAD_INPUT == 2
    assert done.stdout == ""
    assert done.stderr.startswith("usage: rip-opt")
    assert "rip-opt: error: give a command (list, show, ltl, plan, run, bench)" in done.stderr
    helped = _run("--help")
    assert helped.returncode == 0 and helped.stderr == "" and "exit codes" in helped.stdout
