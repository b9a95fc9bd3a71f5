"""The user notebooks execute top to bottom from a clean kernel in quick mode and are stored without outputs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
# notebook -> (figures, markdown outputs) it must produce
EXPECTED = {"replanning.ipynb": (1, 2), "rearrangement.ipynb": (3, 2), "solver_benchmarks.ipynb": (3, 1)}

RUNNER = """
import sys, nbformat
from nbclient import NotebookClient
nb = nbformat.read(sys.argv[1], as_version=4)
NotebookClient(nb, timeout=60, kernel_name="python3", resources={"metadata": {"path": sys.argv[2]}}).execute()
outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
kinds = [set(o.get("data", {})) for o in outputs]
errors = [o for o in outputs if o.get("output_type") == "error"]
print(sum("image/png" in k for k in kinds), sum("text/markdown" in k for k in kinds), len(errors))
"""


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_is_stored_without_outputs(name: str) -> None:
    notebook = json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))
    code = [c for c in notebook["cells"] if c["cell_type"] == "code"]
    assert code and all(not c["outputs"] and c["execution_count"] is None for c in code)
    assert notebook["metadata"]["kernelspec"]["name"] == "python3"


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_executes_in_quick_mode(name: str, tmp_path: Path) -> None:
    env = {key: value for key, value in os.environ.items() if key != "MPLBACKEND"}  # the kernel's inline backend
    env["RIP_OPT_QUICK"] = "1"
    completed = subprocess.run([sys.executable, "-c", RUNNER, str(NOTEBOOKS / name), str(NOTEBOOKS)],
                               capture_output=True, text=True, timeout=120, check=False, env=env, cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr[-3000:]
    images, tables, errors = (int(n) for n in completed.stdout.strip().splitlines()[-1].split())
    assert errors == 0
    assert (images, tables) == EXPECTED[name]
