"""The informative planner (DESIGN §5): tree planner, plan record, exact path scoring, grasp point."""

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
from rip_opt.informative.plan import InformativePlan, PlannerTree, PlanStatus
from rip_opt.informative.planner import InformativeTreePlanner

__all__ = [
    "GraspCircle",
    "InformativePlan",
    "InformativeTreePlanner",
    "PathScore",
    "PlanStatus",
    "PlannerTree",
    "evaluate_path",
    "evaluate_paths",
    "grasp_point",
    "input_set",
    "log_det_cost",
    "path_cost",
    "path_is_free",
]
