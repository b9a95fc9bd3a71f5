"""Refactoring guard for the mission runner (issue 15): the built-in scenarios, seeds 0 and 1, give the
action logs recorded by ``tests/data/mission_action_logs.json``.  This module reads the file and compares a
run with it; the test (``test_action_log_matches_the_recorded_run``) lives in
``tests/sim/test_paper_missions.py``, whose module runs these 14 missions once for all its checks.

The file was made by running the runner as it stood before ``sim/`` was split into its rooms (trace
recorder, action log, waypoint following, Fix mode), with the planner's and refinement's wall-clock
limits lifted (``overrides`` in the file) so every budget is an iteration count and a seed fixes the
run on any machine.  A change meant to move these results (another part's planner or controller
change) regenerates the file with a note in the commit; a pure refactor must leave it as it is.

History: the first recording (pre-split runner, commit 94ef0fe) was moved by other parts' intended
changes (the planner's branch and bound and escalation, the filter's answer checks); the pre-split
runner was then re-recorded on the code of commit 824efa9 and the split runner reproduced all 14 runs
on that same code.  The file was regenerated again at commit 5cb85cf with the split runner, after
further intended changes (seeded draws in blocks in the tree search, the footprint carry route, the
controller's caches) moved the logs; from here it guards the runner against unintended changes.

The numbers depend on the numerical libraries' versions (rearrangement/1 ended 0.4 s earlier under the
packages of a fresh install than in the recording), so the file records the versions it was made under
(``recorded_under``: the locked test environment of ``.ci/test.lock`` on CPython 3.11, where it was
re-recorded with only rearrangement/1 changed), and the test is skipped, saying so, in an environment with
other versions.  The split of the runner into an agent and a world (``rip_opt.agent``,
``rip_opt.sim.builtin_world``) reproduces all 14 runs exactly.  Issue 31 re-recorded rearrangement/1
alone (same status and actions, one more replan, 11 s shorter): each mapped polygon's ring now starts
where GEOS's normalised form puts it, computed from its own cluster, instead of wherever the union of the
whole map started it — a start that moved with every polygon added anywhere and, through the order of
the R-function fold, changed the field of polygons far away; that map is what the incremental update
reproduces exactly.  The other 13 runs are unchanged.
"""

from __future__ import annotations

import json
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from rip_opt.sim import MissionResult

DATA = Path(__file__).resolve().parents[1] / "data" / "mission_action_logs.json"
RECORDED = json.loads(DATA.read_text(encoding="utf-8"))


def _drift() -> list[str]:
    """The recorded versions this environment does not have."""
    here = {"python": f"{sys.version_info.major}.{sys.version_info.minor}"}
    wanted = RECORDED["recorded_under"]
    return [f"{name} {want} (here {here.get(name) or version(name)})" for name, want in wanted.items()
            if (here.get(name) or version(name)) != want]


def action_log(result: MissionResult) -> dict:
    """What the recording keeps of a run: status, actions (atom, ok, Fix, start, end), replans, time."""
    return {
        "status": str(getattr(result.status, "value", result.status)),
        "actions": [{"atom": a.atom, "ok": a.success, "fix": a.fix, "start": round(a.start_time, 2),
                     "end": round(a.end_time, 2)} for a in result.actions],
        "n_replans": len(result.replans), "sim_time": round(result.sim_time, 2),
    }


def check_recorded(key: str, result: MissionResult) -> None:
    """Assert that ``result`` (the run ``key`` = "scenario/seed" with :data:`RECORDED`'s overrides) gives the
    recorded action log; skip, saying why, under other package versions than the recording's."""
    drift = _drift()
    if drift:
        pytest.skip("the action logs were recorded under " + ", ".join(drift) + "; install .ci/test.lock to check them")
    got = action_log(result)
    expected = RECORDED["runs"][key]
    assert got["status"] == expected["status"]
    assert [(a["atom"], a["ok"], a["fix"]) for a in got["actions"]] == \
        [(a["atom"], a["ok"], a["fix"]) for a in expected["actions"]]
    for mine, theirs in zip(got["actions"], expected["actions"], strict=True):
        assert mine["start"] == pytest.approx(theirs["start"], abs=0.011)
        assert mine["end"] == pytest.approx(theirs["end"], abs=0.011)
    assert got["n_replans"] == expected["n_replans"]
    assert got["sim_time"] == pytest.approx(expected["sim_time"], abs=0.011)
