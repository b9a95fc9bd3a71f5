"""Simulation of the whole architecture (DESIGN §8), one room per job.

``runner`` the mission loop and the primitives (drive, grasp, release); ``following`` the
waypoint-following loop with the replanning checks; ``fix_mode`` Fix mode; ``trace`` the trace, belief
snapshots and clearance; ``action_log`` the action slots, planner calls, replans and executed word;
``outcome`` the primitives' typed outcomes; ``result`` the value types of a finished mission;
``placement``, ``routing`` and ``sensing`` the geometry helpers; ``mission`` the ``run_mission`` entry.
"""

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
from rip_opt.sim.runner import MissionRunner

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
