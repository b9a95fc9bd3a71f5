"""notebooks/tree_vs_refined.ipynb executes top to bottom from a clean kernel in quick mode, outputs cleared in git."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "tree_vs_refined.ipynb"

RUNNER = """
import sys, nbformat
from nbclient import NotebookClient
nb = nbformat.read(sys.argv[1], as_version=4)
NotebookClient(nb, timeout=50, kernel_name="python3").execute()
outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
kinds = [set(o.get("data", {})) for o in outputs]
print(sum("image/png" in k for k in kinds), sum("text/markdown" in k for k in kinds))
"""


def test_notebook_is_stored_without_outputs() -> None:
    cells = json.loads(NOTEBOOK.read_text(encoding="utf-8"))["cells"]
    code = [c for c in cells if c["cell_type"] == "code"]
    assert code and all(not c["outputs"] and c["execution_count"] is None for c in code)


def test_notebook_executes_in_quick_mode() -> None:
    env = {key: value for key, value in os.environ.items() if key != "MPLBACKEND"}  # the kernel's inline backend
    env["RIP_OPT_QUICK"] = "1"
    completed = subprocess.run([sys.executable, "-c", RUNNER, str(NOTEBOOK)], capture_output=True, text=True,
                               timeout=90, check=False, env=env)
    assert completed.returncode == 0, completed.stderr[-3000:]
    images, tables = (int(n) for n in completed.stdout.strip().splitlines()[-1].split())
    assert images == 3 and tables == 1  # front: map and det curves; the generated instances; the table
