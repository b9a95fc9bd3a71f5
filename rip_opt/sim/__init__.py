"""Worlds for the agent, and running a mission in one (docs/concepts/agent-and-worlds.md#worlds).

``world`` the world interface and the audit every world keeps; ``builtin_world`` the built-in world (the
scenario's truth, integration, range sensor, camera draws, gripper); ``irsim_world`` IR-SIM behind the same
interface (extra ``irsim``); ``loop`` an agent stepped in a world and the result judged from both sides;
``trace`` the world's clearance bookkeeping; ``result`` the value types of a finished mission; ``audit``
independent checks of a result; ``mission`` the ``run_mission`` entry; ``runner`` an agent and the built-in
world as one object.

Importing the package loads the entry points and the result types; the agent (and with it the controller,
the planners, the symbolic controller and the solvers) loads with the first mission or on first access to
``MissionRunner``.
"""

from typing import TYPE_CHECKING

from rip_opt._lazy import lazy_exports
from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.sim.mission import apply_overrides, run_mission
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
