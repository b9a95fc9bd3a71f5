"""``import rip_opt.sim`` loads the entry points and result types only (issue 13).

Each check runs in a fresh interpreter and reads ``sys.modules``: deterministic, not timed (the timing
against ``import cvxpy`` is benchmarks/bench_import.py).  The heavy parts — the optimisation front ends
and solvers, the controller with its filter, the planners, the symbolic controller, the runner — must
load with the first mission, and the names that moved behind a lazy access must still resolve.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

DEFERRED = (
    # third-party solvers and front ends the default path never or only later needs
    "cvxpy", "casadi", "clarabel", "daqp", "scipy", "networkx", "matplotlib",
    # our own rooms that load with the first mission
    "rip_opt.sim.runner", "rip_opt.agent.agent", "rip_opt.formulations.cbf_qp", "rip_opt.formulations.info_refine",
    "rip_opt.reactive.controller", "rip_opt.informative", "rip_opt.informative.planner",
    "rip_opt.symbolic", "rip_opt.symbolic.controller", "rip_opt.belief",
    # standard-library modules pulled in only by scenario resources (tempfile, shutil)
    "importlib.resources", "tempfile",
)


def _loaded_after(code: str) -> set[str]:
    """The modules in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120)
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_import_rip_opt_sim_leaves_the_heavy_modules_unloaded() -> None:
    loaded = _loaded_after("import rip_opt.sim")
    assert "rip_opt.sim.mission" in loaded and "rip_opt.sim.result" in loaded  # the probe really imported it
    early = sorted(m for m in DEFERRED if m in loaded)
    assert early == [], f"import rip_opt.sim loaded {early}"


def test_the_probe_sees_modules_that_do_load() -> None:
    # the same probe reports the deferred modules once a mission's runner is touched, so the check above
    # would fail if they were imported eagerly
    loaded = _loaded_after("import rip_opt.sim\nrip_opt.sim.MissionRunner")
    for name in ("rip_opt.sim.runner", "rip_opt.formulations.cbf_qp", "rip_opt.reactive.controller",
                 "rip_opt.informative.planner", "rip_opt.symbolic.controller", "daqp"):
        assert name in loaded, name


@pytest.mark.parametrize("name", ["MissionRunner", "run_mission", "MissionResult", "apply_overrides"])
def test_the_package_names_still_resolve(name: str) -> None:
    import rip_opt.sim

    assert name in rip_opt.sim.__all__ and name in dir(rip_opt.sim)
    value = getattr(rip_opt.sim, name)
    assert value.__module__.startswith("rip_opt.sim.")

