"""What a user reads when an input is not a file, and where a bad formula went wrong (issue 25).

A FIFO given as a scenario (which would block a reader forever) and a folder are named for what they are, by
the command line and by ``run_mission`` alike; a bad formula through ``rip-opt run --task`` keeps its caret on
its own line under the formula, as ``rip-opt ltl`` prints it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from rip_opt.sim import run_mission


def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rip_opt", *args], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ, MPLBACKEND="Agg"), check=False)


def test_a_bad_task_keeps_its_caret_on_its_own_line(tmp_path: Path) -> None:
    done = _cli("run", "front", "--task", "F(grasp(m1) &", "--out", str(tmp_path))
    assert done.returncode == 2
    lines = done.stderr.rstrip("\n").splitlines()
    assert lines[-2].strip() == "F(grasp(m1) &"
    caret = lines[-1]
    assert caret.strip() == "^" and caret.index("^") == lines[-2].index("F") + len("F(grasp(m1) &")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_fifo_is_named_as_such_not_as_missing(tmp_path: Path) -> None:
    fifo = tmp_path / "world.toml"
    os.mkfifo(fifo)
    result = run_mission(fifo)
    assert result.status == "invalid_scenario" and "not a regular file (it is a FIFO)" in result.reason
    done = _cli("run", str(fifo), "--out", str(tmp_path), timeout=60)
    assert done.returncode == 2 and "not a regular file (it is a FIFO)" in done.stderr


def test_a_folder_is_named_as_such_by_run_mission(tmp_path: Path) -> None:
    result = run_mission(tmp_path)
    assert result.status == "invalid_scenario"
    assert "is a folder, not a regular file" in result.reason and "does not exist" not in result.reason
