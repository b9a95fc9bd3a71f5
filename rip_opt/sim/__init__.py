"""Simulation of the whole architecture (DESIGN §8), one room per job.

``runner`` the mission loop and the primitives (drive, grasp, release); ``following`` the
waypoint-following loop with the replanning checks; ``fix_mode`` Fix mode; ``trace`` the trace, belief
snapshots and clearance; ``action_log`` the action slots, planner calls, replans and executed word;
``outcome`` the primitives' typed outcomes; ``result`` the value types of a finished mission;
``placement``, ``routing`` and ``sensing`` the geometry helpers; ``mission`` the ``run_mission`` entry.

Importing the package loads the entry points and the result types; the runner (and with it the
controller, the planners, the symbolic controller and the solvers) loads with the first mission or on
first access to ``MissionRunner``.
"""

from typing import TYPE_CHECKING

from rip_opt._lazy import lazy_exports
from rip_opt.sim.mission import apply_overrides, run_mission
from rip_opt.sim.outcome import FailureKind, Outcome
from rip_opt.sim.result import (
    ActionKind,
    ActionRecord,
    BrakeEvent,
    Collision,
    FixEvent,
    MissionResult,
    MissionStatus,
    PlanRecord,
    ReplanCondition,
    ReplanEvent,
    Trace,
    WordLetter,
)

if TYPE_CHECKING:
    from rip_opt.sim.runner import MissionRunner as MissionRunner

__all__ = [
    "ActionKind",
    "ActionRecord",
    "BrakeEvent",
    "Collision",
    "FailureKind",
    "FixEvent",
    "MissionResult",
    "MissionRunner",
    "MissionStatus",
    "Outcome",
    "PlanRecord",
    "ReplanCondition",
    "ReplanEvent",
    "Trace",
    "WordLetter",
    "apply_overrides",
    "run_mission",
]

__getattr__, __dir__ = lazy_exports(__name__, {"MissionRunner": "rip_opt.sim.runner"})
