"""The user notebooks execute top to bottom from a clean kernel in quick mode, are stored without outputs, open
with what they teach and import rip_opt and rip_opt.viz only (study internals listed where no public name exists)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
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


ALL_NOTEBOOKS = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
# Deep imports a notebook may keep because the public API has no equivalent (study internals).
ALLOWED_DEEP = {
    "tree_vs_refined.ipynb": {"rip_opt.formulations.info_refine", "rip_opt.informative.refine",
                              "rip_opt.informative.refine_instances"},
    "solver_benchmarks.ipynb": {"rip_opt.sweep.suites"},
}


@pytest.mark.parametrize("name", ALL_NOTEBOOKS)
def test_notebook_opens_with_what_it_teaches(name: str) -> None:
    cells = json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))["cells"]
    first = "".join(cells[0]["source"])
    assert cells[0]["cell_type"] == "markdown" and first.startswith("# ")
    assert "**What this notebook teaches.**" in first.split("\n\n", 2)[1]


@pytest.mark.parametrize("name", ALL_NOTEBOOKS)
def test_notebook_uses_the_public_api(name: str) -> None:
    import re

    code = "\n".join("".join(c["source"]) for c in json.loads((NOTEBOOKS / name).read_text(encoding="utf-8"))["cells"]
                     if c["cell_type"] == "code")
    modules = set(re.findall(r"^\s*(?:from|import) (rip_opt[\w.]*)", code, re.M))
    deep = {m for m in modules if m not in ("rip_opt", "rip_opt.viz")}
    assert deep <= ALLOWED_DEEP.get(name, set()), f"{name} imports {sorted(deep)} instead of rip_opt / rip_opt.viz"
