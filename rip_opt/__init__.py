"""rip_opt: reactive informative planning for mobile manipulation under LTL tasks.

A disk-shaped unicycle robot with a gripper and a noisy camera finishes pick-and-place tasks written
in Linear Temporal Logic while it is unsure where the objects are and meets obstacles nobody mapped.
The public API (DESIGN.md §10) is re-exported here; heavy parts (CasADi, cvxpy) load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    # errors
    "RipOptError": "rip_opt.errors",
    "ScenarioError": "rip_opt.errors",
    "GeometryError": "rip_opt.errors",
    "BeliefError": "rip_opt.errors",
    "ParameterError": "rip_opt.errors",
    "LTLSyntaxError": "rip_opt.errors",
    "TaskError": "rip_opt.errors",
    "TaskInfeasible": "rip_opt.errors",
    "PlanningError": "rip_opt.errors",
    "SolverFailure": "rip_opt.errors",
    # world
    "Workspace": "rip_opt.world",
    "Region": "rip_opt.world",
    "MovableObject": "rip_opt.world",
    "PolygonObstacle": "rip_opt.world",
    "CircleObstacle": "rip_opt.world",
    "EllipseObstacle": "rip_opt.world",
    "FreeSpace": "rip_opt.world",
    "Scenario": "rip_opt.world",
    "RobotSpec": "rip_opt.world",
    "load_scenario": "rip_opt.world",
    "builtin_scenarios": "rip_opt.world",
    # belief
    "Camera": "rip_opt.belief",
    "Measurement": "rip_opt.belief",
    "Belief": "rip_opt.belief",
    "riccati_map": "rip_opt.belief",
    # symbolic
    "parse_ltl": "rip_opt.symbolic",
    "translate": "rip_opt.symbolic",
    "BuchiAutomaton": "rip_opt.symbolic",
    "SymbolicController": "rip_opt.symbolic",
    "Action": "rip_opt.symbolic",
    "Guard": "rip_opt.symbolic",
    # informative
    "InformativeTreePlanner": "rip_opt.informative",
    "InformativePlan": "rip_opt.informative",
    "refine": "rip_opt.informative.refine",  # the function (the package attribute may be the submodule)
    "PlanStatus": "rip_opt.informative",
    "evaluate_path": "rip_opt.informative",
    "path_cost": "rip_opt.informative",
    # reactive
    "ReactiveController": "rip_opt.reactive",
    # sim
    "run_mission": "rip_opt.sim",
    "MissionResult": "rip_opt.sim",
    "apply_overrides": "rip_opt.sim",
    # params
    "TreePlannerParams": "rip_opt.params.planner",
    "RefineParams": "rip_opt.params.refine",
    "ControllerParams": "rip_opt.params.controller",
    "MissionParams": "rip_opt.params.mission",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module_name = _EXPORTS.get(name)
    if module_name is None:
        raise AttributeError(f"module 'rip_opt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
