"""Static tools see what Python imports: ``rip_opt.formulations`` resolves without running the package.

``formulations/`` is a top-level folder of the repository that installs as ``rip_opt.formulations``.
``rip_opt/formulations`` is a symbolic link to it, so a type checker (and an import-graph tool) finds
the subpackage by walking the tree, in a source checkout and in an editable install, whose ``.pth``
names the repository root.  If the link were lost (a checkout without symlinks, a packaging change)
every ``rip_opt.formulations`` name would silently become ``Any``; this test runs mypy with the
project's configuration on a file of ``reveal_type`` calls and fails when one of them is ``Any`` or
unresolved.  It is skipped when mypy is not installed (it is in the ``test`` extra).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = '''\
import rip_opt
from rip_opt.formulations.cbf_qp import CbfQpFilter, CbfQpSpec, FilterStatus
from rip_opt.formulations.info_refine import InfoRefineProblem

reveal_type(CbfQpSpec)
reveal_type(FilterStatus)
reveal_type(CbfQpFilter)
reveal_type(InfoRefineProblem)
reveal_type(rip_opt.Workspace)
'''

#: Names the probe reveals, in order; each must come out as its own class, not ``Any``.
EXPECTED = (
    "rip_opt.formulations.cbf_qp",
    "rip_opt.formulations.cbf_qp",
    "rip_opt.formulations.cbf_qp",
    "rip_opt.formulations.info_refine",
    "rip_opt.world.workspace",
)


def test_formulations_link_points_at_the_top_level_folder() -> None:
    link = ROOT / "rip_opt" / "formulations"
    assert link.is_symlink(), (
        "rip_opt/formulations must be a symbolic link to ../formulations (git: core.symlinks=true); "
        "without it type checkers cannot resolve rip_opt.formulations in a checkout"
    )
    assert link.resolve() == (ROOT / "formulations").resolve()


@pytest.mark.parametrize("python_version", ["3.10", "3.12"])
def test_mypy_resolves_formulations_names(python_version: str, tmp_path: Path) -> None:
    pytest.importorskip("mypy")
    probe = tmp_path / "probe.py"
    probe.write_text(PROBE, encoding="utf-8")
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
         "--python-version", python_version, "--cache-dir", str(ROOT / ".mypy_cache"), str(probe)],
        cwd=ROOT, capture_output=True, text=True, timeout=600, check=False,
    )
    output = run.stdout + run.stderr
    assert run.returncode == 0, f"mypy failed on Python {python_version}:\n{output}"
    revealed = re.findall(r'probe\.py:\d+: note: Revealed type is "(.*)"', output)
    assert len(revealed) == len(EXPECTED), output
    for text, module in zip(revealed, EXPECTED, strict=True):
        assert text != "Any", f"an unresolved name came out as Any: {text}"
        assert module in text, f"expected a type from {module}, got {text}"


def test_import_contracts_hold() -> None:
    """The layer rules of docs/concepts/architecture.md, as import-linter contracts in pyproject.toml."""
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed")
    run = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stdout + run.stderr
