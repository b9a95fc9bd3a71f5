"""Packaging (issue 15): licence, changelog, one version, ``python -m rip_opt``, exit codes, typed API, logging.

References are independent of the code under test: ``pyproject.toml`` read with tomllib, the source of
``rip_opt/__init__.py`` read with ``ast``, a fresh interpreter for ``python -m``.
"""

from __future__ import annotations

import ast
import logging
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

import rip_opt
from rip_opt.cli import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, exit_code, main
from rip_opt.errors import (
    BeliefError,
    GeometryError,
    LTLSyntaxError,
    OutputError,
    ParameterError,
    PlanningError,
    ScenarioError,
    TaskError,
    TaskInfeasible,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def test_license_file_matches_pyproject() -> None:
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("MIT License") and "WITHOUT WARRANTY OF ANY KIND" in text


def test_the_version_has_one_source() -> None:
    version = PYPROJECT["project"]["version"]
    assert rip_opt.__version__ == metadata.version("rip_opt") == version
    init = (ROOT / "rip_opt" / "__init__.py").read_text(encoding="utf-8")
    assert version not in init  # not written a second time
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert re.search(rf"^## {re.escape(version)} - \d{{4}}-\d\d-\d\d$", changelog, re.M)
    assert re.search(r"^## Unreleased$", changelog, re.M)


def test_version_option(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"rip-opt {PYPROJECT['project']['version']}"


def test_python_dash_m_runs_the_command_line() -> None:
    done = subprocess.run([sys.executable, "-m", "rip_opt", "show", "no_such_scenario"], capture_output=True,
                          text=True, timeout=120, check=False)
    assert done.returncode == EXIT_BAD_INPUT
    assert done.stderr.startswith("rip-opt: error: unknown scenario") and "Traceback" not in done.stderr


@pytest.mark.parametrize(("error", "code"), [
    (ScenarioError("x"), EXIT_BAD_INPUT), (GeometryError("x"), EXIT_BAD_INPUT), (BeliefError("x"), EXIT_BAD_INPUT),
    (ParameterError("x"), EXIT_BAD_INPUT), (LTLSyntaxError("x", "F (", 3), EXIT_BAD_INPUT),
    (TaskError("x"), EXIT_BAD_INPUT), (OutputError("x"), EXIT_BAD_INPUT),
    (TaskInfeasible("x"), EXIT_FAILED), (PlanningError("x"), EXIT_FAILED),
    (RuntimeError("x"), EXIT_FAILED), (ValueError("not ours"), EXIT_FAILED),
])
def test_exit_codes_of_errors(error: Exception, code: int) -> None:
    assert exit_code(error) == code


def test_exit_codes_of_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "front", "-o", str(tmp_path / "f.png")]) == EXIT_OK
    assert main(["ltl", "F(grasp(m1) & grasp(m2))"]) == EXIT_FAILED  # infeasible: two actions at once
    assert main(["ltl", "F(grasp(m1) &"]) == EXIT_BAD_INPUT
    assert main(["plan", "front", "--object", "m1", "--iterations", "-3"]) == EXIT_BAD_INPUT
    assert main([]) == EXIT_BAD_INPUT
    assert main(["show"]) == EXIT_BAD_INPUT  # the scenario (or --pyrobosim WORLD.yaml) is missing
    capsys.readouterr()


def test_every_lazy_export_is_typed_for_checkers() -> None:
    """Each name of ``_EXPORTS`` is imported under ``TYPE_CHECKING`` from the same module, as ``X as X``."""
    tree = ast.parse((ROOT / "rip_opt" / "__init__.py").read_text(encoding="utf-8"))
    exports: dict[str, str] = {}
    typed: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and getattr(node.target, "id", "") == "_EXPORTS":
            exports = ast.literal_eval(node.value)  # type: ignore[arg-type]
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            for stmt in node.body:
                assert isinstance(stmt, ast.ImportFrom)
                for alias in stmt.names:
                    assert alias.asname == alias.name  # explicit re-export
                    typed[alias.name] = str(stmt.module)
    assert exports and typed == exports
    for name, module in exports.items():  # and the lazy loader gives the object the checker sees
        assert getattr(rip_opt, name) is getattr(sys.modules[module], name)
    assert sorted(exports) == rip_opt.__all__


@pytest.mark.slow
def test_mypy_sees_the_real_classes(tmp_path: Path) -> None:
    mypy_api = pytest.importorskip("mypy.api")
    probe = tmp_path / "probe.py"
    probe.write_text("import rip_opt\nreveal_type(rip_opt.Workspace)\nreveal_type(rip_opt.run_mission)\n")
    out, err, _ = mypy_api.run([str(probe), "--no-incremental", "--ignore-missing-imports",
                                "--follow-imports=silent", "--python-version", "3.10"])
    assert "rip_opt.world.workspace.Workspace" in out, out + err
    assert "rip_opt.sim.result.MissionResult" in out, out + err


def test_mypy_targets_the_oldest_supported_python() -> None:
    oldest = re.fullmatch(r">=(\d+\.\d+)", PYPROJECT["project"]["requires-python"])
    assert oldest and PYPROJECT["tool"]["mypy"]["python_version"] == oldest.group(1)


def test_the_package_logger_has_a_null_handler() -> None:
    handlers = logging.getLogger("rip_opt").handlers
    assert any(isinstance(h, logging.NullHandler) for h in handlers)
