"""The informative plan record and the tree it came from (docs/concepts/informative-planning.md#the-plan).

Indexing (the paper's eq. Prob1): the waypoints are ``w(0..F)`` with ``w(0) = x0``; the robot measures
at every waypoint, and the measurement at ``w(k)`` turns ``Σ(k)`` into ``Σ(k+1) = ξ(w(k), Σ(k))``.
So every per-``k`` covariance array has ``F + 2`` entries, ``k = 0..F+1``: entry 0 is the prior, entry
``k + 1`` the covariance after measuring at ``w(k)``.  The cost is ``J = Σ_{k=0}^{F} det Σ_i(k+1)``
(:func:`rip_opt.informative.evaluation.path_cost`) and the plan is feasible iff
``det Σ_i(F+1) ≤ ε``.  The grasp point ``x*`` is appended after ``w(F)``; no measurement is counted
there.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from rip_opt.errors import PlanningError
from rip_opt.formulations.info_refine import IpoptStatus


class PlanStatus(str, enum.Enum):
    """Outcome of a planning call."""

    SUCCESS = "success"
    """A path with ``det Σ_i(F+1) ≤ ε`` and a collision-free grasp point."""
    NO_INFORMATIVE_PATH = "no_informative_path"
    """No node of the tree reached ``det Σ_i ≤ ε`` within the budget (after escalation): not a proof."""
    NO_GRASP_POINT = "no_grasp_point"
    """No point of the grasp circle ``r + ρ_i`` around ``μ_i`` is free (sampled circle): provably impossible."""
    NOT_LOCALISABLE = "not_localisable"
    """The certified lower bound is infinite: no path of any horizon (or within ``max_depth``) reaches
    ``det Σ_i ≤ ε`` (:mod:`rip_opt.informative.lower_bound`): provably impossible."""

    @property
    def provably_impossible(self) -> bool:
        """True for the statuses that are proofs (no grasp point, infinite lower bound)."""
        return self in (PlanStatus.NO_GRASP_POINT, PlanStatus.NOT_LOCALISABLE)

    @property
    def explanation(self) -> str:
        """What the status means for the object, in words a user reads in a failure reason."""
        return _EXPLANATIONS[self]


_EXPLANATIONS = {
    PlanStatus.SUCCESS: "a path measures it well enough to grasp",
    PlanStatus.NO_INFORMATIVE_PATH: ("the tree found no path that measures it well enough within its budget, "
                                     "escalations included (not a proof that none exists)"),
    PlanStatus.NO_GRASP_POINT: "no point of the grasp circle around its estimate is free, so it cannot be reached",
    PlanStatus.NOT_LOCALISABLE: ("no path from here can measure it well enough, whatever its length "
                                 "(certified: the lower bound is infinite)"),
}


def _frozen_array(value: object, dtype: type = float) -> np.ndarray:
    arr: np.ndarray = np.array(value, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class PlannerTree:
    """The tree a planning run grew, as flat arrays (node 0 is the root, ``parents[0] = -1``).

    ``dets[n]`` is ``det Σ_i`` after the measurement at node ``n``'s position and ``costs[n]`` the
    cost of the path from the root to ``n`` (same definition as :attr:`InformativePlan.cost`).
    """

    positions: np.ndarray
    parents: np.ndarray
    depths: np.ndarray
    costs: np.ndarray
    dets: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "positions", _frozen_array(self.positions).reshape(-1, 2))
        n = self.positions.shape[0]
        for name, dtype in (("parents", np.int64), ("depths", np.int64), ("costs", float), ("dets", float)):
            arr = _frozen_array(getattr(self, name), dtype)
            if arr.shape != (n,):
                raise ValueError(f"PlannerTree.{name} must have shape ({n},), got {arr.shape}")
            object.__setattr__(self, name, arr)

    @property
    def n_nodes(self) -> int:
        return int(self.positions.shape[0])

    def edges(self) -> tuple[np.ndarray, np.ndarray]:
        """Start and end points ``(E, 2)`` of every edge parent → child."""
        child = np.flatnonzero(self.parents >= 0)
        return self.positions[self.parents[child]], self.positions[child]


@dataclass(frozen=True, eq=False)
class InformativePlan:
    r"""Waypoints that localise ``object_id`` and the grasp point, with their offline statistics.

    Arrays (read-only), ``F`` = horizon = number of moves:

    * ``waypoints`` ``(F+1, 2)``, ``waypoints[0]`` = start;
    * ``offline_means`` ``(F+2, N, 2)`` (the prior mean at every ``k``: the offline mean never moves);
    * ``offline_covariances`` ``(F+2, 2N, 2N)`` joint covariances, ``target_covariances`` ``(F+2, 2, 2)``
      the target's marginal, ``dets`` ``(F+2,)`` its determinants, indexed as in the module docstring;
    * ``history`` ``(h, 3)``: rows ``(iteration, seconds, cost)`` each time the best cost improved
      (the anytime curve).

    ``cost`` is $J = \sum_{k=0}^{F} \det\Sigma_i(k+1)$, ``log_det_cost`` is
    $\sum_{k=0}^{F} \log\det\Sigma_i(k+1)$.
    ``lower_bound`` is the certified $LB \le J^*$ (``inf`` when no path can localise the target),
    ``min_horizon`` the certified minimum number of moves, ``certified_gap`` $= J / LB$;
    ``escalations`` counts the budget escalations the run took.  When the
    status is ``NO_INFORMATIVE_PATH`` the waypoints are the tree's most informative branch (the node
    with the smallest $\det\Sigma_i$) for information only; ``succeeded`` is then false.

    Other fields: ``object_index`` (the target's row in the belief), ``grasp_point`` (``x*``, ``None``
    without one), ``epsilon`` (the localisation threshold $\varepsilon$), ``status`` (:class:`PlanStatus`),
    ``iterations``, ``nodes`` and ``expansions`` (search effort), ``time`` and ``time_to_first`` (s:
    the whole call, and until the first informative node), ``seed``, ``stop_reason`` (why the search
    stopped), ``tree`` (the search tree when kept, for plots), ``source`` (``"tree"`` or
    ``"refined"``), ``refinement_info`` / ``refinement`` (what the refinement did), ``bound_reason``
    and ``bound_time`` (what the lower-bound computation reported and its time, s).
    """

    object_id: str
    object_index: int
    waypoints: np.ndarray
    grasp_point: np.ndarray | None
    offline_means: np.ndarray
    offline_covariances: np.ndarray
    target_covariances: np.ndarray
    dets: np.ndarray
    cost: float
    log_det_cost: float
    epsilon: float
    status: PlanStatus
    iterations: int = 0
    nodes: int = 0
    expansions: int = 0
    time: float = 0.0
    time_to_first: float | None = None
    seed: int = 0
    stop_reason: str = ""
    history: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    tree: PlannerTree | None = None
    source: str = "tree"
    refinement: RefinementRecord | None = None
    """What the refinement did with this plan (:func:`rip_opt.refine`; ``None`` before it)."""
    lower_bound: float = 0.0
    min_horizon: int | None = None
    bound_reason: str = ""
    bound_time: float = 0.0
    escalations: int = 0

    def __post_init__(self) -> None:
        w = _frozen_array(self.waypoints).reshape(-1, 2)
        horizon = w.shape[0] - 1
        if horizon < 0:
            raise ValueError("InformativePlan needs at least the start waypoint")
        object.__setattr__(self, "waypoints", w)
        if self.grasp_point is not None:
            g = _frozen_array(self.grasp_point).reshape(2)
            object.__setattr__(self, "grasp_point", g)
        expected = {
            "offline_means": (horizon + 2, None, 2),
            "offline_covariances": (horizon + 2, None, None),
            "target_covariances": (horizon + 2, 2, 2),
            "dets": (horizon + 2,),
        }
        for name, shape in expected.items():
            arr = _frozen_array(getattr(self, name))
            if arr.ndim != len(shape) or any(s is not None and a != s for a, s in zip(arr.shape, shape, strict=True)):
                raise ValueError(f"InformativePlan.{name} must have shape {shape} (None = any), got {arr.shape}")
            object.__setattr__(self, name, arr)
        n_obj = self.offline_means.shape[1]
        if self.offline_covariances.shape[1:] != (2 * n_obj, 2 * n_obj):
            raise ValueError("InformativePlan.offline_covariances must be (F+2, 2N, 2N) for the N objects of the means")
        object.__setattr__(self, "history", _frozen_array(self.history).reshape(-1, 3))
        object.__setattr__(self, "status", PlanStatus(self.status))

    @property
    def refinement_info(self) -> Mapping[str, object] | None:
        """The refinement record as a plain mapping (read :attr:`refinement` instead; kept for old callers)."""
        return None if self.refinement is None else self.refinement.as_mapping()

    @property
    def succeeded(self) -> bool:
        """True iff the status is success (localised and a grasp point exists)."""
        return self.status is PlanStatus.SUCCESS

    @property
    def gap_percent(self) -> float:
        """``100 (J / LB − 1)``: how far above the certified bound the cost is, in percent.  A plan on the bound
        can come out a rounding error below it (``LB`` is computed in information form, ``J`` with the Kalman
        covariance form: equal in exact arithmetic there); within ``1e-9`` relative that shows as 0, and
        anything further below is shown as it is."""
        gap = self.certified_gap
        return 0.0 if -1e-9 < gap - 1.0 < 0.0 else 100.0 * (gap - 1.0)

    @property
    def certified_gap(self) -> float:
        """``J / LB`` (≥ 1 for a feasible plan; ``inf`` without a positive finite bound, nan when not localised)."""
        if not self.localised or not math.isfinite(self.cost):
            return math.nan
        if not (math.isfinite(self.lower_bound) and self.lower_bound > 0):
            return math.inf
        return float(self.cost / self.lower_bound)

    @property
    def horizon(self) -> int:
        """``F``: the number of moves (waypoints minus one)."""
        return int(self.waypoints.shape[0] - 1)

    @property
    def final_det(self) -> float:
        """``det Σ_i(F+1)``: the target's uncertainty after the last measurement."""
        return float(self.dets[-1])

    @property
    def localised(self) -> bool:
        """``det Σ_i(F+1) ≤ ε``."""
        return self.final_det <= self.epsilon

    @property
    def path(self) -> np.ndarray:
        """The waypoints followed by the grasp point (when there is one), ``(F+2, 2)`` or ``(F+1, 2)``."""
        if self.grasp_point is None:
            return self.waypoints
        out = np.vstack([self.waypoints, self.grasp_point[None, :]])
        out.setflags(write=False)
        return out

    @property
    def path_length(self) -> float:
        """Euclidean length of :attr:`path` (metres)."""
        p = self.path
        return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) if p.shape[0] > 1 else 0.0

    def summary(self) -> str:
        """One line: status, horizon, cost, final det, timing."""
        first = "n/a" if self.time_to_first is None else f"{self.time_to_first:.3f} s"
        cost = f"{self.cost:.6g}" if math.isfinite(self.cost) else "inf"
        gap = self.certified_gap
        cert = f", within {self.gap_percent:.1f} % of optimal (certified)" if math.isfinite(gap) else ""
        return (f"{self.status.value}: object {self.object_id}, F = {self.horizon}, cost J = {cost}{cert}, "
                f"det Σ_i(F+1) = {self.final_det:.3e} (ε = {self.epsilon:.1e}), {self.iterations} iterations, "
                f"{self.nodes} nodes, {self.time:.3f} s (first feasible {first}), seed {self.seed}")


class RefineOutcome(str, enum.Enum):
    """What the refinement did with a tree plan."""

    ACCEPTED = "accepted"
    DISABLED = "disabled"
    NOT_APPLICABLE = "not_applicable"
    """The tree plan failed, or has no move to refine (F = 0)."""
    NO_CELLS = "no_cells"
    SOLVER_FAILED = "solver_failed"
    COLLISION = "collision"
    NOT_LOCALISED = "not_localised"
    NOT_BETTER = "not_better"
    NO_GRASP_POINT = "no_grasp_point"


@dataclass(frozen=True, eq=False)
class RefinementRecord:
    """The record of one refinement (stored as ``InformativePlan.refinement``).

    Costs of the tree path and of the refined candidate on the exact model: ``*_cost`` is the
    paper's ``J = Σ_{k=0}^{F} det Σ_i(k+1)``, ``*_log_det_cost`` is ``Σ log det Σ_i(k+1)`` (the NLP's
    objective); the candidate's are of the path after trailing waypoints were dropped, and
    ``candidate_log_det_cost_full`` is that of the whole candidate at the tree's horizon (comparable
    with ``tree_log_det_cost`` term for term).  ``nan`` where there is no candidate.
    ``candidate_waypoints`` is the (cut) refined path ``(F'+1, 2)`` whether accepted or not.
    The candidate and solver fields are those of the accepted solve (else of the first solve, from
    the tree path); ``ipopt_time``, ``ipopt_iterations``, ``build_time`` and ``stages`` are summed
    over every solve; ``reduction_solves`` counts the second-start solves (module docstring, step 5)
    and ``reduced_horizon`` says whether the returned path came from one of them.
    """

    outcome: RefineOutcome
    reason: str
    source: str
    tree_cost: float
    tree_log_det_cost: float
    tree_horizon: int
    candidate_cost: float = math.nan
    candidate_log_det_cost: float = math.nan
    candidate_log_det_cost_full: float = math.nan
    candidate_horizon: int = -1
    candidate_final_det: float = math.nan
    candidate_waypoints: np.ndarray | None = None
    ipopt_status: IpoptStatus = IpoptStatus.NOT_SOLVED
    """IPOPT's status of the accepted (else first) solve; ``NOT_SOLVED`` when no NLP was solved."""
    ipopt_iterations: int = 0
    ipopt_time: float = 0.0
    build_time: float = 0.0
    solver_reused: bool = False
    stages: int = 0
    nlp_objective: float = math.nan
    cells_cut: int = 0
    vis_dropped: int = 0
    dropped_waypoints: int = 0
    reduction_solves: int = 0
    reduced_horizon: bool = False
    total_time: float = 0.0
    lower_bound: float = math.nan
    """Certified ``LB ≤ J`` of every feasible path whose moves are at most the refinement's step
    (:mod:`rip_opt.informative.lower_bound`; ``nan`` when not known).  IPOPT meets the step bound up
    to its feasibility tolerance, so a refined path at the bound can show a gap of ``1 − 1e-9``."""
    bound_time: float = 0.0

    @property
    def accepted(self) -> bool:
        return self.outcome is RefineOutcome.ACCEPTED

    @property
    def returned_cost(self) -> float:
        """``J`` of the plan refine returned: the candidate's when accepted, else the tree's."""
        return self.candidate_cost if self.accepted else self.tree_cost

    @property
    def tree_gap(self) -> float:
        """Certified gap of the tree plan, ``J_tree / LB`` (``nan`` without a bound)."""
        return _gap(self.tree_cost, self.lower_bound)

    @property
    def certified_gap(self) -> float:
        """Certified gap of the returned plan, ``J_returned / LB`` (≥ 1; ``nan`` without a bound)."""
        return _gap(self.returned_cost, self.lower_bound)

    @property
    def ipopt_converged(self) -> bool:
        """Whether IPOPT reported a solved NLP (:data:`rip_opt.formulations.info_refine.SUCCESS_STATUSES`)."""
        return self.ipopt_status.converged

    @property
    def status_text(self) -> str:
        """IPOPT's status as text, else the outcome's (what a log line or a CSV cell shows)."""
        return self.ipopt_status.text or self.outcome.value

    def as_mapping(self) -> dict[str, object]:
        """The record as a plain mapping of strings and numbers (enums as their values, ``NOT_SOLVED`` as ``""``)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["outcome"] = self.outcome.value
        out["ipopt_status"] = self.ipopt_status.text
        out["accepted"] = self.accepted
        return out

    @classmethod
    def of(cls, plan: InformativePlan) -> RefinementRecord:
        """``plan.refinement``; raises if the plan never went through refine."""
        record = plan.refinement
        if record is None:
            raise PlanningError("this plan carries no refinement record; pass it through rip_opt.refine first")
        return record


def _gap(cost: float, bound: float) -> float:
    return float(cost / bound) if math.isfinite(cost) and math.isfinite(bound) and bound > 0 else math.nan
