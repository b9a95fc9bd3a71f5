"""Refinement of a tree plan by trajectory optimisation, accepted only when it is better
(docs/concepts/informative-planning.md#acceptance).

``refine(plan, workspace, camera, belief, ...)``:

1. **Cells.**  Around every tree segment ``w(k) → w(k+1)`` a convex free-space cell ``C_k``
   (:mod:`rip_opt.informative.cells`) against the planning free space of the tree (known + sensed
   obstacles, the object disks, the boundary, all dilated by ``r``) and the target's disk.  Where an
   end of the segment has line of sight to ``μ_i`` the cell is also cut away from the object's
   shadows (:mod:`rip_opt.informative.visibility`), so a waypoint that saw the object keeps seeing it.
2. **Visibility held fixed.**  ``vis(k) = 1`` in the NLP iff the tree's ``w(k)`` has line of sight to
   ``μ_i`` *and* one of its cells ``C_{k−1}``, ``C_k`` was cut to the visible region (``w(0)`` is fixed,
   its line of sight is exact).  The sensing range is the NLP's smooth factor.  A waypoint with line
   of sight in neither cell counts no information in the NLP (conservative: the exact model can only
   give it more).
3. **NLP** (:mod:`rip_opt.formulations.info_refine`): ``min Σ_k log det Σ_i(k+1)`` over ``w(1..F)`` with
   the tree's horizon, steps ``≤ δ_max``, the cells, and ``det Σ_i(F+1) ≤ ε (1 − margin)``, warm-started
   from the tree path, optionally through a continuation in the sigmoid width ``τ``.
4. **Exact re-scoring** with the tree's own functions (:func:`evaluate_path`, :func:`path_is_free`):
   the refined path is cut after the first waypoint whose measurement reaches ``det Σ_i ≤ ε`` (the
   rest is no longer needed), gets the grasp point of the new last waypoint, and is accepted iff
   every waypoint and segment is collision-free, ``det Σ_i(F'+1) ≤ ε`` and the paper's cost
   ``J = Σ det Σ_i(k+1)`` is not above the tree's.  Otherwise the tree plan is returned with the reason.
5. **Second start (horizon reduction).**  Out of range every term of ``J`` is ``det Σ_i(0)``, so ``J``
   is set by how many waypoints come before the first one in range.  Each cell holds waypoint ``k``
   near the *tree's* waypoint ``k``, so a start that dawdles (a tree path longer than needed) keeps
   every later waypoint behind, however the NLP moves them.  With ``horizon_reduction`` the best path
   so far (the accepted candidate, else the tree path) is shortened greedily
   (:func:`shortcut_path`: jump to the farthest later waypoint whose segment is free), resampled to
   ``F' = min(⌈L/δ⌉, F_best − 1)`` moves of equal length (:func:`resample_path`; with ``F'δ < L`` the
   points stop short and the NLP must close the gap), padded with "stay" moves to the tree's
   horizon ``F``, and the same NLP (same horizon, same solver) is solved again from it with new
   cells, at the final ``τ``.  The result goes through step 4 unchanged and replaces the incumbent
   only if its exact cost is lower; rounds repeat up to ``reduction_rounds`` times and stop at the
   first that does not improve, or once ``F'`` would fall below the bound ``⌈(‖x0 − μ_i‖ − range)/δ⌉``
   (:func:`steps_lower_bound`) that no path can beat.

Either way the returned plan carries a :class:`RefinementRecord` as ``plan.refinement``: both costs
of both paths, the certified lower bound ``LB`` for paths with moves ``≤ step_max``
(:mod:`rip_opt.informative.lower_bound`; the tree's own when its step covers ``step_max``) with the
certified gaps ``J_tree / LB`` and ``J_returned / LB``, the outcome (:class:`RefineOutcome`),
IPOPT's status (:class:`IpoptStatus`), iterations and time (summed over every solve).
``plan.refinement_info`` (a plain mapping) and :meth:`RefinementRecord.of` remain for old callers.
Solver failures never raise; bad inputs raise :class:`PlanningError` or :class:`ParameterError`.

The planner that grew the tree holds the map, camera, radii and the objects-as-obstacles choice the
refinement needs: ``planner.refine(plan, belief)`` (:func:`refine_with_planner`) passes them;
:func:`refine` takes them one by one.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypedDict

import numpy as np
from shapely.geometry import box
from shapely.geometry.base import BaseGeometry

from rip_opt.belief import Belief, Camera
from rip_opt.errors import ParameterError, PlanningError
from rip_opt.formulations import info_refine as ir
from rip_opt.formulations.info_refine import IpoptStatus
from rip_opt.informative.cells import Cell, CellFailure, grow_cell
from rip_opt.informative.context import HasPlanningContext, PlanningContext
from rip_opt.informative.evaluation import PathScore, evaluate_path, log_det_cost, path_is_free
from rip_opt.informative.grasp import grasp_point
from rip_opt.informative.lower_bound import BoundModel
from rip_opt.informative.model import PlanningWorld, build_world
from rip_opt.informative.plan import InformativePlan, PlanStatus, RefinementRecord, RefineOutcome
from rip_opt.informative.shortcut import shortcut_path
from rip_opt.informative.visibility import shadow_region
from rip_opt.params.refine import RefineParams
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import BUFFER_INFLATION, Workspace

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class RefineCells:
    """The cells of a tree path and the NLP's visibility flags (module docstring, steps 1–2)."""

    cells: tuple[Cell, ...]
    vis: np.ndarray
    sight: np.ndarray
    cut: np.ndarray


def _shift_rows(count: int, base: int) -> int:
    return base * max(1, math.ceil(count / base))


def build_cells(
    waypoints: np.ndarray,
    world: PlanningWorld,
    mean: np.ndarray,
    disk_radius: float,
    params: RefineParams,
    reach: float,
) -> RefineCells | CellFailure:
    """Cells ``C_0..C_{F−1}`` of a tree path and the NLP's ``vis`` (module docstring)."""
    w = np.asarray(waypoints, dtype=float)
    horizon = w.shape[0] - 1
    free = world.tree_space.region
    sight = world.sight.visible(w, np.broadcast_to(mean, w.shape))
    shadows = shadow_region(mean, world.obstacle_geometries, reach)
    if shadows is None:
        sight = np.zeros_like(sight)
    cells: list[Cell] = []
    cut = np.zeros(horizon, dtype=bool)
    frames = []

    def grow(start: np.ndarray, end: np.ndarray, blocked: BaseGeometry, visibility: bool = False) -> Cell | CellFailure:
        return grow_cell(start, end, blocked, margin=params.cell_margin, clearance=params.cell_clearance,
                         disk_center=mean, disk_radius=disk_radius, visibility=visibility,
                         max_planes=params.max_cell_planes)

    for k in range(horizon):
        frame = _box(np.minimum(w[k], w[k + 1]) - params.cell_margin, np.maximum(w[k], w[k + 1]) + params.cell_margin)
        blocked = frame.difference(free)
        frames.append((frame, blocked))
        cell: Cell | CellFailure | None = None
        if shadows is not None and sight[k] and sight[k + 1]:
            attempt = grow(w[k], w[k + 1], _with_shadows(blocked, shadows, frame), visibility=True)
            if isinstance(attempt, Cell):
                cell, cut[k] = attempt, True
        if cell is None:
            cell = grow(w[k], w[k + 1], blocked)
        if isinstance(cell, CellFailure):
            return CellFailure(f"cell {k}: {cell.reason}")
        cells.append(cell)
    # a waypoint with line of sight in no cut cell: cut one of its cells around it alone (the other end of
    # that segment must then move into the visible cell; C_0 must keep x0, so it is never re-seeded)
    if shadows is not None:
        for j in range(1, horizon + 1):
            if not sight[j] or cut[j - 1] or (j < horizon and cut[j]):
                continue
            for k in (j - 1, j):
                if k == 0 or k >= horizon or cut[k]:
                    continue
                frame, blocked = frames[k]
                attempt = grow(w[j], w[j], _with_shadows(blocked, shadows, frame), visibility=True)
                if isinstance(attempt, Cell):
                    cells[k], cut[k] = attempt, True
                    break
    covered = np.zeros(horizon + 1, dtype=bool)
    covered[0] = True  # w(0) = x0 is fixed: its line of sight is exact
    covered[1:] |= cut
    covered[:-1] |= cut
    vis = (sight & covered).astype(float)
    return RefineCells(tuple(cells), vis, sight, cut)


def _with_shadows(blocked: BaseGeometry, shadows: BaseGeometry, frame: BaseGeometry) -> BaseGeometry:
    return blocked.union(shadows.intersection(frame)) if not shadows.is_empty else blocked


def _box(lo: np.ndarray, hi: np.ndarray) -> BaseGeometry:
    return box(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _options(params: RefineParams, rows: int) -> ir.InfoRefineOptions:
    try:
        return ir.InfoRefineOptions(max_iter=params.max_iter, max_cpu_time=params.max_cpu_time, tol=params.tol,
                                    linear_solver=params.linear_solver, warm_start=params.warm_start,
                                    cell_rows=rows)
    except ir.InfoRefineOptionsError as exc:
        raise ParameterError(f"refine parameters: {exc}") from exc


def _kept(plan: InformativePlan, record: RefinementRecord) -> InformativePlan:
    logger.info("refinement kept the tree plan: %s (%s)", record.outcome.value, record.reason)
    return dataclasses.replace(plan, source="tree", refinement=record)


def refine(
    plan: InformativePlan,
    workspace: Workspace,
    camera: Camera,
    belief: Belief,
    *,
    robot_radius: float,
    object_radii: Mapping[str, float],
    sensed_obstacles: Sequence[Obstacle] = (),
    objects_as_obstacles: bool = True,
    params: RefineParams | None = None,
    cache: ir.InfoRefineSolverCache | None = None,
) -> InformativePlan:
    """The refined plan when it is feasible and not worse on the exact model, else ``plan`` (module docstring).

    ``workspace``, ``sensed_obstacles``, ``robot_radius``, ``object_radii``, ``objects_as_obstacles``
    and ``belief`` must be those the tree planned with (the belief's mean is the plan's offline mean);
    ``cache`` keeps built IPOPT solvers across calls.  The returned plan's ``source`` is ``"refined"``
    or ``"tree"`` and its ``refinement_info`` holds a :class:`RefinementRecord`.

    Parameters
    ----------
    plan : InformativePlan
        The tree's plan (a successful one is refined; any other is returned as it is).
    workspace : Workspace
        The map the tree planned in.
    camera : Camera
        The camera model.
    belief : Belief
        The belief the tree planned from.
    robot_radius : float
        The disk the waypoints are planned for (m).
    object_radii : mapping of str to float
        Radius of each object.
    sensed_obstacles : sequence of Obstacle
        The sensed obstacles of the planning map.
    objects_as_obstacles : bool
        Whether the other objects are obstacles to the path.
    params : RefineParams, optional
        The NLP's parameters (defaults when omitted).
    cache : InfoRefineSolverCache, optional
        Built solvers, reused across calls of the same shape.

    Returns
    -------
    InformativePlan
        The refined plan, or ``plan`` itself with the reason in its refinement record.

    Raises
    ------
    PlanningError
        When the inputs do not match the plan (another belief, object or workspace).
    ParameterError
        For parameters of the wrong type.
    """
    t0 = time.perf_counter()
    if not isinstance(plan, InformativePlan):
        raise PlanningError(f"plan must be an InformativePlan, got {type(plan).__name__}")
    if not isinstance(workspace, Workspace):
        raise PlanningError(f"workspace must be a rip_opt Workspace, got {type(workspace).__name__}")
    if not isinstance(camera, Camera):
        raise PlanningError(f"camera must be a rip_opt Camera, got {type(camera).__name__}")
    if not isinstance(belief, Belief):
        raise PlanningError(f"belief must be a rip_opt Belief, got {type(belief).__name__}")
    params = RefineParams() if params is None else params
    if not isinstance(params, RefineParams):
        raise ParameterError(f"params must be RefineParams, got {type(params).__name__}")
    target = belief.index(plan.object_id)
    if target != plan.object_index:
        raise PlanningError(f"the plan's object {plan.object_id!r} has index {plan.object_index} but "
                            f"{target} in the belief; pass the belief the tree planned with")
    if not np.allclose(plan.offline_means[0], belief.mean, rtol=0.0, atol=1e-12):
        raise PlanningError("the belief's mean differs from the plan's offline mean; pass the belief the tree "
                            "planned with")
    radius = float(robot_radius)
    if not (math.isfinite(radius) and radius >= 0):
        raise PlanningError(f"robot_radius must be finite and non-negative, got {robot_radius}")
    radii = {str(k): float(v) for k, v in object_radii.items()}

    base = RefinementRecord(outcome=RefineOutcome.DISABLED, reason="", source="tree", tree_cost=plan.cost,
                            tree_log_det_cost=plan.log_det_cost, tree_horizon=plan.horizon,
                            lower_bound=plan.lower_bound if plan.lower_bound > 0 else math.nan)

    def keep(outcome: RefineOutcome, reason: str, fields: _RecordFields | None = None) -> InformativePlan:
        record = dataclasses.replace(base, outcome=outcome, reason=reason, total_time=time.perf_counter() - t0,
                                     **(fields or {}))
        return _kept(plan, record)

    if not params.enabled:
        return keep(RefineOutcome.DISABLED, "refinement disabled (refine.enabled = false)")
    if plan.status is not PlanStatus.SUCCESS:
        return keep(RefineOutcome.NOT_APPLICABLE, f"the tree plan's status is {plan.status.value}")
    if plan.horizon == 0:
        return keep(RefineOutcome.NOT_APPLICABLE, "the tree plan has no move to refine (F = 0)")

    world = build_world(workspace, sensed_obstacles, radius, belief, radii, target, objects_as_obstacles)
    tree_w = np.asarray(plan.waypoints)
    moves = np.linalg.norm(np.diff(tree_w, axis=0), axis=1)
    step_max = params.step_max if params.step_max is not None else float(np.max(moves))
    if not step_max > 0:
        return keep(RefineOutcome.NOT_APPLICABLE, "the tree path never moves; set refine.step_max to refine it")
    bound_value, bound_time = _certified_bound(plan, world, workspace, camera, belief, target, step_max,
                                               float(np.max(moves)))
    base = dataclasses.replace(base, lower_bound=bound_value, bound_time=bound_time)
    mean = np.asarray(belief.mean[target], dtype=float)
    name = belief.names[target]
    x_min, y_min, x_max, y_max = workspace.bounds
    setup = _Setup(plan=plan, world=world, camera=camera, belief=belief, target=target, mean=mean,
                   disk_radius=radii[name] + radius * BUFFER_INFLATION, contact=radii[name] + radius,
                   reach=2.0 * math.hypot(x_max - x_min, y_max - y_min), step_max=step_max, params=params,
                   cache=ir.InfoRefineSolverCache() if cache is None else cache)

    first = _attempt(tree_w, params.tau_schedule, setup, 0)
    if first.outcome is RefineOutcome.NO_CELLS:
        return keep(RefineOutcome.NO_CELLS, first.reason)
    attempts = [first]
    best = first if first.accepted else None
    if params.horizon_reduction:
        bound = max(1, steps_lower_bound(tree_w[0], mean, camera.sensing_range, step_max))
        path = tree_w if best is None or best.candidate is None else best.candidate
        for _ in range(params.reduction_rounds):
            polyline = shortcut_path(path, world.tree_space, params.cell_clearance)
            length = float(np.sum(np.linalg.norm(np.diff(polyline, axis=0), axis=1)))
            steps = min(math.ceil(length / step_max - 1e-9), path.shape[0] - 2)
            if steps < bound:
                break
            guess = _stay_until(resample_path(polyline, steps, step_max), plan.horizon)
            attempt = _attempt(guess, (params.tau,), setup, first.rows)
            attempts.append(attempt)
            incumbent = best.cost if best is not None else plan.cost
            if not (attempt.accepted and attempt.cost < incumbent and attempt.candidate is not None):
                break
            best = attempt
            path = attempt.candidate
    totals: _RecordFields = {
        "ipopt_time": sum(a.ipopt_time for a in attempts), "build_time": sum(a.build_time for a in attempts),
        "ipopt_iterations": sum(a.iterations for a in attempts), "stages": sum(a.stages for a in attempts),
        "solver_reused": all(a.solver_reused for a in attempts), "reduction_solves": len(attempts) - 1,
    }
    if best is None:
        return keep(first.outcome, first.reason, {**first.fields, **totals})
    reduced = best is not first
    merged: _RecordFields = {**best.fields, **totals}
    how = f" (from the shortcut start, horizon {best.horizon})" if reduced else ""
    record = dataclasses.replace(base, outcome=RefineOutcome.ACCEPTED, source="refined",
                                 reason=f"exact cost J {plan.cost:.6g} -> {best.cost:.6g}{how}",
                                 total_time=time.perf_counter() - t0, reduced_horizon=reduced,
                                 **merged)
    logger.info("refinement accepted: %s", record.reason)
    assert best.candidate is not None and best.score is not None and best.grasp is not None
    return _refined_plan(plan, best.candidate, best.grasp, best.score, belief, target, record)


def _certified_bound(plan: InformativePlan, world: PlanningWorld, workspace: Workspace, camera: Camera,
                     belief: Belief, target: int, step_max: float, longest_move: float) -> tuple[float, float]:
    """The lower bound valid for the refinement's paths (moves ``≤ step_max``) and the time it took.

    The tree's bound holds for every path whose moves are at most the tree's longest input, which is at
    least the tree path's longest move; so with ``step_max`` not above that move the tree's
    ``plan.lower_bound`` is reused, else the bound is computed for ``step_max``
    (:class:`rip_opt.informative.lower_bound.BoundModel`).  ``nan`` if it cannot be computed.
    """
    if plan.lower_bound > 0 and step_max <= longest_move:
        return float(plan.lower_bound), 0.0
    t0 = time.perf_counter()
    try:
        model = BoundModel(world, workspace.boundary_geometry, np.asarray(plan.waypoints[0]), belief, target, camera,
                           step_max)
        value = float(model.bound(plan.epsilon).value)
    except PlanningError as exc:
        logger.info("no lower bound for the refinement: %s", exc)
        value = math.nan
    return value, time.perf_counter() - t0


def refine_in_context(
    context: PlanningContext,
    plan: InformativePlan,
    belief: Belief,
    *,
    params: RefineParams | None = None,
    cache: ir.InfoRefineSolverCache | None = None,
) -> InformativePlan:
    """:func:`refine` in a :class:`~rip_opt.informative.context.PlanningContext`: the workspace, camera,
    robot and object radii, sensed obstacles and objects-as-obstacles choice the tree planned with.

    What ``InformativeTreePlanner.refine(plan, belief, …)`` runs with the planner's ``context``;
    ``belief`` is the one the tree planned with.
    """
    return refine(plan, context.workspace, context.camera, belief, robot_radius=context.robot_radius,
                  object_radii=context.object_radii, sensed_obstacles=context.sensed_obstacles,
                  objects_as_obstacles=context.objects_as_obstacles, params=params, cache=cache)


def refine_with_planner(
    planner: HasPlanningContext,
    plan: InformativePlan,
    belief: Belief,
    *,
    params: RefineParams | None = None,
    cache: ir.InfoRefineSolverCache | None = None,
) -> InformativePlan:
    """:func:`refine_in_context` with the context of ``planner`` (the planner that grew ``plan``)."""
    return refine_in_context(planner.context, plan, belief, params=params, cache=cache)


class _RecordFields(TypedDict, total=False):
    """The :class:`RefinementRecord` fields one solve (or the sum over the solves) fills in."""

    ipopt_status: IpoptStatus
    nlp_objective: float
    cells_cut: int
    vis_dropped: int
    candidate_cost: float
    candidate_log_det_cost: float
    candidate_log_det_cost_full: float
    candidate_horizon: int
    candidate_final_det: float
    candidate_waypoints: np.ndarray
    dropped_waypoints: int
    ipopt_time: float
    build_time: float
    ipopt_iterations: int
    stages: int
    solver_reused: bool
    reduction_solves: int


@dataclass(frozen=True, eq=False)
class _Setup:
    """What every refinement solve of one call shares."""

    plan: InformativePlan
    world: PlanningWorld
    camera: Camera
    belief: Belief
    target: int
    mean: np.ndarray
    disk_radius: float
    contact: float
    reach: float
    step_max: float
    params: RefineParams
    cache: ir.InfoRefineSolverCache


@dataclass(frozen=True, eq=False)
class _Attempt:
    """One NLP solve from one initial path, re-scored on the exact model (module docstring, steps 1–4).

    ``outcome`` is ``ACCEPTED`` iff the candidate passes every check against the tree plan; ``fields``
    are the record fields of this solve.
    """

    outcome: RefineOutcome
    reason: str
    fields: _RecordFields
    ipopt_time: float = 0.0
    build_time: float = 0.0
    iterations: int = 0
    stages: int = 0
    solver_reused: bool = True
    rows: int = 0
    candidate: np.ndarray | None = None
    score: PathScore | None = None
    grasp: np.ndarray | None = None

    @property
    def accepted(self) -> bool:
        return self.outcome is RefineOutcome.ACCEPTED

    @property
    def cost(self) -> float:
        return self.score.cost if self.score is not None else math.inf

    @property
    def horizon(self) -> int:
        return -1 if self.candidate is None else self.candidate.shape[0] - 1


def _stay_until(path: np.ndarray, horizon: int) -> np.ndarray:
    """``path`` (n, 2) followed by "stay" moves at its last waypoint up to ``horizon + 1`` waypoints."""
    extra = horizon + 1 - path.shape[0]
    return path if extra <= 0 else np.vstack([path, np.repeat(path[-1:], extra, axis=0)])


def _attempt(initial: np.ndarray, taus: Sequence[float], setup: _Setup, min_rows: int) -> _Attempt:
    """Cells around ``initial`` (F+1, 2), the NLP over the sigmoid widths ``taus``, the exact checks.

    The solver is built for at least ``min_rows`` half-planes per cell (so a second start can reuse
    the first start's solver).
    """
    plan, world, params, target = setup.plan, setup.world, setup.params, setup.target
    belief, camera = setup.belief, setup.camera
    built = build_cells(initial, world, setup.mean, setup.disk_radius, params, setup.reach)
    if isinstance(built, CellFailure):
        return _Attempt(RefineOutcome.NO_CELLS, built.reason, {})
    rows = max(min_rows, _shift_rows(max(c.rows for c in built.cells), params.cell_rows))
    options = _options(params, rows)
    try:
        problem = ir.InfoRefineProblem(
            x0=initial[0], waypoints_init=initial[1:], prior_cov=belief.marginal_cov(target), mean=setup.mean,
            cells=tuple((c.a, c.b) for c in built.cells), vis=built.vis, sensing_range=camera.sensing_range,
            sigma0=camera.sigma0, kappa=camera.kappa, tau=taus[0], step_max=setup.step_max,
            epsilon=plan.epsilon * (1.0 - params.epsilon_margin), distance_smoothing=params.distance_smoothing)
    except ir.InfoRefineProblemError as exc:
        raise PlanningError(f"could not set up the refinement NLP: {exc}") from exc

    ipopt_time = build_time = 0.0
    iterations = 0
    reused = True
    result: ir.InfoRefineResult | None = None
    guess = initial[1:]
    for stage, tau in enumerate(taus):
        stage_problem = dataclasses.replace(problem, tau=tau, waypoints_init=guess)
        result = ir.solve_info_refine(stage_problem, options, setup.cache)
        ipopt_time += result.solve_time
        build_time += result.build_time
        iterations += max(0, result.iterations)
        reused = reused and result.solver_reused
        logger.debug("refine F=%d stage %d tau=%.3g: %s (%d it, %.3f s)", problem.horizon, stage, tau,
                     result.status, result.iterations, result.solve_time)
        if np.all(np.isfinite(result.waypoints)) and result.status in ir.SUCCESS_STATUSES:
            guess = np.asarray(result.waypoints)
    assert result is not None
    fields: _RecordFields = {
        "ipopt_status": result.status, "nlp_objective": result.objective, "cells_cut": int(np.sum(built.cut)),
        "vis_dropped": int(np.sum(built.sight) - np.sum(built.vis)),
    }

    def made(outcome: RefineOutcome, reason: str, candidate: np.ndarray | None = None, score: PathScore | None = None,
             grasp: np.ndarray | None = None) -> _Attempt:
        return _Attempt(outcome, reason, fields, ipopt_time=ipopt_time, build_time=build_time, iterations=iterations,
                        stages=len(taus), solver_reused=reused, rows=rows, candidate=candidate, score=score,
                        grasp=grasp)
    if not result.success:
        why = result.message or "no converged feasible point"
        return made(RefineOutcome.SOLVER_FAILED, f"IPOPT returned {result.status}: {why}")

    full = np.vstack([initial[:1], result.waypoints])
    full_score = evaluate_path(full, belief, target, camera, world.sight)
    reached = np.flatnonzero(full_score.dets[1:] <= plan.epsilon)
    last = int(reached[0]) if reached.size else full.shape[0] - 1
    candidate = full[:last + 1]
    score = evaluate_path(candidate, belief, target, camera, world.sight)
    dropped = full.shape[0] - candidate.shape[0]
    fields.update({
        "candidate_cost": score.cost, "candidate_log_det_cost": float(log_det_cost(score.dets)),
        "candidate_log_det_cost_full": float(log_det_cost(full_score.dets)),
        "candidate_horizon": candidate.shape[0] - 1, "candidate_final_det": float(score.dets[-1]),
        "candidate_waypoints": _frozen(candidate), "dropped_waypoints": dropped,
    })

    if not path_is_free(candidate, world.tree_space):
        return made(RefineOutcome.COLLISION, "a refined waypoint or segment is not collision-free on the exact "
                      "model")
    if not score.dets[-1] <= plan.epsilon:
        return made(RefineOutcome.NOT_LOCALISED, f"the refined path ends at det Σ_i = {score.dets[-1]:.4g} > ε = "
                      f"{plan.epsilon:.4g} on the exact model")
    if not score.cost <= plan.cost:
        return made(RefineOutcome.NOT_BETTER, f"exact cost J = {score.cost:.6g} of the refined path is above the "
                      f"tree's {plan.cost:.6g}")
    grasp = grasp_point(setup.mean, setup.contact, candidate[-1], world.grasp_space)
    if grasp is None:
        return made(RefineOutcome.NO_GRASP_POINT, "no free grasp point near the refined path's last waypoint")
    return made(RefineOutcome.ACCEPTED, "", candidate=candidate, score=score, grasp=grasp)


def steps_lower_bound(start: np.ndarray, mean: np.ndarray, sensing_range: float, step: float) -> int:
    """Fewest moves before a waypoint can be within ``sensing_range`` of ``mean``: ``⌈(‖x0 − μ‖ − range)/δ⌉``.

    After ``k`` moves of length ``≤ δ``, ``‖w(k) − μ‖ ≥ ‖x0 − μ‖ − kδ`` (triangle inequality), so no
    waypoint before that index measures; a path localising an object whose prior has ``det Σ_i > ε``
    needs at least one measurement, hence a horizon of at least this many moves (0 when ``x0`` is in range).
    """
    gap = float(np.hypot(*(np.asarray(start, dtype=float) - np.asarray(mean, dtype=float)))) - sensing_range
    return max(0, math.ceil(gap / step - 1e-9))


def resample_path(polyline: np.ndarray, steps: int, step: float) -> np.ndarray:
    """``steps + 1`` points along ``polyline`` at arc lengths ``k · min(L/steps, δ)`` (k = 0..steps).

    Consecutive points are at most ``δ`` apart (a chord is no longer than its arc); with
    ``steps · δ ≥ L`` the last point is the polyline's end, otherwise the points stop short of it.
    """
    p = np.asarray(polyline, dtype=float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    spacing = min(arc[-1] / steps, step)
    s = np.minimum(spacing * np.arange(steps + 1), arc[-1])
    return np.column_stack([np.interp(s, arc, p[:, 0]), np.interp(s, arc, p[:, 1])])


def _frozen(array: np.ndarray) -> np.ndarray:
    out = np.array(array, dtype=float)
    out.setflags(write=False)
    return out


def _refined_plan(plan: InformativePlan, waypoints: np.ndarray, grasp: np.ndarray, score: PathScore,
                  belief: Belief, target: int, record: RefinementRecord) -> InformativePlan:
    n_obj = belief.n_objects
    block = slice(2 * target, 2 * target + 2)
    return dataclasses.replace(
        plan,
        waypoints=waypoints,
        grasp_point=grasp,
        offline_means=np.broadcast_to(belief.mean, (waypoints.shape[0] + 1, n_obj, 2)),
        offline_covariances=score.covariances,
        target_covariances=score.covariances[:, block, block],
        dets=score.dets,
        cost=score.cost,
        log_det_cost=float(log_det_cost(score.dets)),
        source="refined",
        refinement=record,
        lower_bound=record.lower_bound if math.isfinite(record.lower_bound) else plan.lower_bound,
    )


__all__ = ["IpoptStatus", "RefineCells", "RefineOutcome", "RefinementRecord", "build_cells", "refine",
           "refine_with_planner", "resample_path", "shortcut_path", "steps_lower_bound"]
