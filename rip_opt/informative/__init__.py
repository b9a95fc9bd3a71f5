"""The informative planner (docs/concepts/informative-planning.md#grasp-point): tree planner, plan record, exact path
scoring, grasp point.

The refinement (docs/concepts/informative-planning.md#refinement, :mod:`rip_opt.informative.refine`, CasADi) loads on
first use of
``refine`` so importing the tree planner stays light; its record (:class:`RefinementRecord`) lives
beside the plan that carries it.
"""

from rip_opt._lazy import lazy_exports
from rip_opt.informative.context import PlanningContext
from rip_opt.informative.evaluation import (
    PathScore,
    evaluate_path,
    evaluate_paths,
    log_det_cost,
    path_cost,
    path_is_free,
)
from rip_opt.informative.grasp import GraspCircle, grasp_point
from rip_opt.informative.inputs import input_set
from rip_opt.informative.lower_bound import BoundStatus, LowerBound, lower_bound
from rip_opt.informative.plan import InformativePlan, PlannerTree, PlanStatus, RefinementRecord, RefineOutcome
from rip_opt.informative.planner import InformativeTreePlanner

_LAZY = {"refine": "rip_opt.informative.refine"}

__all__ = [
    "BoundStatus",
    "GraspCircle",
    "InformativePlan",
    "InformativeTreePlanner",
    "LowerBound",
    "PathScore",
    "PlanStatus",
    "PlannerTree",
    "PlanningContext",
    "RefineOutcome",
    "RefinementRecord",
    "evaluate_path",
    "evaluate_paths",
    "grasp_point",
    "input_set",
    "log_det_cost",
    "lower_bound",
    "path_cost",
    "path_is_free",
    "refine",
]


__getattr__, __dir__ = lazy_exports(__name__, _LAZY)
