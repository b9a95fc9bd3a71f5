"""Simulation of the whole architecture: true world, sensing, robot integration, mission runner (DESIGN §8)."""

from rip_opt.sim.mission import apply_overrides, run_mission
from rip_opt.sim.result import ActionRecord, FixEvent, MissionResult, PlanRecord, ReplanEvent, Trace
from rip_opt.sim.runner import MissionRunner

__all__ = [
    "ActionRecord",
    "FixEvent",
    "MissionResult",
    "MissionRunner",
    "PlanRecord",
    "ReplanEvent",
    "Trace",
    "apply_overrides",
    "run_mission",
]
