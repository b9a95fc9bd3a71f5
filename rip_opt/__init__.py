"""rip_opt: reactive informative planning for mobile manipulation under LTL tasks.

A disk-shaped unicycle robot with a gripper and a noisy camera finishes pick-and-place tasks written
in Linear Temporal Logic while it is unsure where the objects are and meets obstacles nobody mapped.
The public API (docs/api/index.md) is re-exported here; heavy parts (CasADi, cvxpy) load on first use.
"""

from __future__ import annotations

import importlib
import logging
from typing import TYPE_CHECKING, Any

__version__: str  # read from the package metadata on first access (__getattr__ below)

# A library never configures logging: without a handler of the application's, nothing is printed.
logging.getLogger(__name__).addHandler(logging.NullHandler())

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
    "OutputError": "rip_opt.errors",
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
    "MissionStatus": "rip_opt.sim",
    "apply_overrides": "rip_opt.sim",
    # params
    "TreePlannerParams": "rip_opt.params.planner",
    "RefineParams": "rip_opt.params.refine",
    "ControllerParams": "rip_opt.params.controller",
    "MissionParams": "rip_opt.params.mission",
}

__all__ = sorted(_EXPORTS)

if TYPE_CHECKING:  # the real types for type checkers and IDEs (``X as X`` re-exports); at run time the names
    # load lazily through __getattr__ below
    from rip_opt.belief import Belief as Belief
    from rip_opt.belief import Camera as Camera
    from rip_opt.belief import Measurement as Measurement
    from rip_opt.belief import riccati_map as riccati_map
    from rip_opt.errors import BeliefError as BeliefError
    from rip_opt.errors import GeometryError as GeometryError
    from rip_opt.errors import LTLSyntaxError as LTLSyntaxError
    from rip_opt.errors import OutputError as OutputError
    from rip_opt.errors import ParameterError as ParameterError
    from rip_opt.errors import PlanningError as PlanningError
    from rip_opt.errors import RipOptError as RipOptError
    from rip_opt.errors import ScenarioError as ScenarioError
    from rip_opt.errors import TaskError as TaskError
    from rip_opt.errors import TaskInfeasible as TaskInfeasible
    from rip_opt.informative import InformativePlan as InformativePlan
    from rip_opt.informative import InformativeTreePlanner as InformativeTreePlanner
    from rip_opt.informative import PlanStatus as PlanStatus
    from rip_opt.informative import evaluate_path as evaluate_path
    from rip_opt.informative import path_cost as path_cost
    from rip_opt.informative.refine import (
        refine as refine,
    )
    from rip_opt.params.controller import (
        ControllerParams as ControllerParams,
    )
    from rip_opt.params.mission import (
        MissionParams as MissionParams,
    )
    from rip_opt.params.planner import (
        TreePlannerParams as TreePlannerParams,
    )
    from rip_opt.params.refine import (
        RefineParams as RefineParams,
    )
    from rip_opt.reactive import (
        ReactiveController as ReactiveController,
    )
    from rip_opt.sim import MissionResult as MissionResult
    from rip_opt.sim import MissionStatus as MissionStatus
    from rip_opt.sim import apply_overrides as apply_overrides
    from rip_opt.sim import run_mission as run_mission
    from rip_opt.symbolic import Action as Action
    from rip_opt.symbolic import BuchiAutomaton as BuchiAutomaton
    from rip_opt.symbolic import Guard as Guard
    from rip_opt.symbolic import SymbolicController as SymbolicController
    from rip_opt.symbolic import parse_ltl as parse_ltl
    from rip_opt.symbolic import translate as translate
    from rip_opt.world import CircleObstacle as CircleObstacle
    from rip_opt.world import EllipseObstacle as EllipseObstacle
    from rip_opt.world import FreeSpace as FreeSpace
    from rip_opt.world import MovableObject as MovableObject
    from rip_opt.world import PolygonObstacle as PolygonObstacle
    from rip_opt.world import Region as Region
    from rip_opt.world import RobotSpec as RobotSpec
    from rip_opt.world import Scenario as Scenario
    from rip_opt.world import Workspace as Workspace
    from rip_opt.world import builtin_scenarios as builtin_scenarios
    from rip_opt.world import load_scenario as load_scenario


def _installed_version() -> str:
    """The version in the installed package's metadata (its one source is pyproject.toml).

    Read on first access of ``rip_opt.__version__``, not at import: ``importlib.metadata`` costs more
    than the rest of ``import rip_opt``."""
    from importlib import metadata

    try:
        return metadata.version("rip_opt")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a tree that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        version = _installed_version()
        globals()[name] = version
        return version
    module_name = _EXPORTS.get(name)
    if module_name is None:
        raise AttributeError(f"module 'rip_opt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
