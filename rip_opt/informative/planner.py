"""The informative tree planner: sparse waypoints that localise one object, then the grasp point
(docs/concepts/informative-planning.md#grasp-point).

Problem (the paper's eq. Prob1), for the object ``i`` to grasp:

    min_{F, w(0..F)}  J = Σ_{k=0}^{F} det Σ_i(k+1)
    s.t.  det Σ_i(F+1) ≤ ε,  w(k+1) = w(k) + δ(k), δ(k) ∈ U,  w(0) = x0,
          w(k) and the segment w(k) → w(k+1) in free space (known + sensed obstacles),
          Σ(k+1) = ξ(w(k), Σ(k))  (Riccati map, visibility judged at μ).

Solved by the sampling-based tree of :mod:`rip_opt.informative.search` (anytime: the cheapest
feasible node found within the budget), followed by the grasp point ``x*`` of
:mod:`rip_opt.informative.grasp`.  The chosen path is re-scored on the exact model with
:func:`rip_opt.informative.evaluation.evaluate_path`, which gives the joint offline covariances.

Certificate: before the search the planner computes the lower bound ``LB`` of
:mod:`rip_opt.informative.lower_bound`.  ``LB = ∞`` proves that no path localises the target
(status ``NOT_LOCALISABLE``, no search); otherwise the search stops early once ``J ≤ (1 + tol) LB``,
prunes nodes by their cost-to-go bound, and every plan carries ``lower_bound`` and ``certified_gap``.

Not found is not impossible: a budget that ends with no feasible node (or a certified gap above
``escalate_gap``) is multiplied by ``escalation_factor``, up to ``escalation_rounds`` times, before the
plan reports ``NO_INFORMATIVE_PATH`` ("none within the budget", never a proof).  Before the first
escalation round (also when the tree is exhausted), the geodesic seeds of
:mod:`rip_opt.informative.geodesic` (``geodesic_seeds``) are grafted onto the tree; the search stops there
if they bring the cost within ``gap_tolerance`` of the bound; if the gap is still above ``escalate_gap``,
the bound is tightened by the chord reach (``tighten_bound``,
:meth:`rip_opt.informative.lower_bound.BoundModel.tighten`) before any more budget is spent, and the
plan carries the tighter certificate.  The seeds are paths that hug the wall
ends into the target's view (and, with a correlated prior, through the other objects' views), with moves
of at most ``step`` that need not be inputs of ``U``.  Their nodes are computed like every other node,
so the plan's cost stays the exact model cost of its waypoints.  The provable failures have their own
statuses: ``NOT_LOCALISABLE`` (``LB = ∞``: no reachable viewpoint suffices, or the
target's viewpoints are cut off from the start) and ``NO_GRASP_POINT`` (no free point on the grasp
circle).

Deterministic for a given seed: the default budgets are iteration counts (``time_budget`` is off).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError
from rip_opt.informative.context import PlanningContext
from rip_opt.informative.evaluation import evaluate_path, log_det_cost
from rip_opt.informative.geodesic import COMFORT_MARGIN, SEED_MARGIN, seed_paths
from rip_opt.informative.grasp import GraspCircle
from rip_opt.informative.inputs import input_set
from rip_opt.informative.lower_bound import BoundModel, BoundStatus, LowerBound
from rip_opt.informative.model import GoalField, PlanningWorld, build_world
from rip_opt.informative.plan import InformativePlan, PlannerTree, PlanStatus
from rip_opt.informative.search import TreeSearch
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace

if TYPE_CHECKING:
    from rip_opt.formulations.info_refine import InfoRefineSolverCache
    from rip_opt.params.refine import RefineParams

logger = logging.getLogger(__name__)

#: Zero moves a geodesic seed may add at its end (further readings at the best viewpoint).
SEED_STAYS = 40


class InformativeTreePlanner:
    r"""Plans informative waypoints toward an object to grasp, as :mod:`rip_opt.informative.planner` describes.

    ``workspace`` gives the boundary and the known obstacles; ``sensed_obstacles`` are the obstacles
    discovered so far (the planning map is known + sensed); ``robot_radius`` is ``r``;
    ``object_radii`` maps each object name to $\rho_j$; ``camera`` is the camera model the offline
    Riccati map uses; ``params`` the tree's parameters (:class:`rip_opt.TreePlannerParams`, defaults
    when omitted).
    """

    def __init__(
        self,
        workspace: Workspace,
        camera: Camera,
        params: TreePlannerParams | None = None,
        *,
        robot_radius: float,
        object_radii: Mapping[str, float],
        sensed_obstacles: Sequence[Obstacle] = (),
    ) -> None:
        if not isinstance(workspace, Workspace):
            raise PlanningError(f"workspace must be a rip_opt Workspace, got {type(workspace).__name__}")
        if not isinstance(camera, Camera):
            raise PlanningError(f"camera must be a rip_opt Camera, got {type(camera).__name__}")
        if params is not None and not isinstance(params, TreePlannerParams):
            raise PlanningError(f"params must be TreePlannerParams, got {type(params).__name__}")
        radius = float(robot_radius)
        if not (np.isfinite(radius) and radius >= 0):
            raise PlanningError(f"robot_radius must be finite and non-negative, got {robot_radius}")
        radii = {str(k): float(v) for k, v in object_radii.items()}
        bad = {k: v for k, v in radii.items() if not (np.isfinite(v) and v > 0)}
        if bad:
            raise PlanningError(f"object radii must be positive and finite, got {bad}")
        self.workspace = workspace
        self.camera = camera
        self.params = params if params is not None else TreePlannerParams()
        self.robot_radius = radius
        self.object_radii: Mapping[str, float] = radii
        self.sensed_obstacles: tuple[Obstacle, ...] = tuple(sensed_obstacles)
        self.inputs, self.stay_index = input_set(self.params)

    @property
    def context(self) -> PlanningContext:
        """The map, camera and radii this planner plans in (what the refinement of its plans needs)."""
        return PlanningContext(self.workspace, self.camera, self.robot_radius, self.object_radii,
                               self.sensed_obstacles, self.params.objects_as_obstacles)

    @classmethod
    def for_scenario(
        cls,
        scenario: Scenario,
        params: TreePlannerParams | None = None,
        sensed_obstacles: Sequence[Obstacle] = (),
    ) -> InformativeTreePlanner:
        """The planner of a scenario: its workspace, robot camera and radius, object radii, ``[planner]`` table."""
        return cls(
            scenario.workspace,
            Camera.for_robot(scenario.robot),
            params if params is not None else scenario.planner,
            robot_radius=scenario.robot.radius,
            object_radii={o.name: o.radius for o in scenario.objects},
            sensed_obstacles=sensed_obstacles,
        )

    def with_obstacles(self, sensed_obstacles: Iterable[Obstacle]) -> InformativeTreePlanner:
        """The same planner with the sensed-obstacle map replaced (for replanning)."""
        return InformativeTreePlanner(self.workspace, self.camera, self.params, robot_radius=self.robot_radius,
                                      object_radii=self.object_radii, sensed_obstacles=tuple(sensed_obstacles))

    def refine(self, plan: InformativePlan, belief: Belief, *, params: RefineParams | None = None,
               cache: InfoRefineSolverCache | None = None) -> InformativePlan:
        """Refine ``plan`` (grown by this planner from ``belief``) by trajectory optimisation
        (docs/concepts/informative-planning.md#refinement):
        :func:`rip_opt.informative.refine.refine_in_context` with :attr:`context` (CasADi loads on first use)."""
        from rip_opt.informative.refine import refine_in_context

        return refine_in_context(self.context, plan, belief, params=params, cache=cache)

    def plan(
        self,
        start: object,
        belief: Belief,
        object_id: str | int,
        *,
        seed: int | None = None,
        return_tree: bool = False,
    ) -> InformativePlan:
        """Informative waypoints from ``start`` (``(x, y)`` or a pose ``(x, y, ψ)``) for ``object_id``.

        ``seed`` overrides ``params.seed``; ``return_tree`` attaches the grown tree to the plan.
        Never raises for an object that cannot be localised or grasped: the plan's status says so.
        Raises :class:`PlanningError` for a start outside free space or malformed inputs.
        """
        t0 = time.perf_counter()
        if not isinstance(belief, Belief):
            raise PlanningError(f"belief must be a rip_opt Belief, got {type(belief).__name__}")
        x0 = self._start(start)
        target = belief.index(object_id)
        name = belief.names[target]
        params = self.params
        run_seed = params.seed if seed is None else int(seed)
        world = build_world(self.workspace, self.sensed_obstacles, self.robot_radius, belief, self.object_radii,
                            target, params.objects_as_obstacles)
        if not bool(world.tree_space.contains(x0[None, :])[0]):
            raise PlanningError(
                f"start {x0.tolist()} is not in free space (robot radius {self.robot_radius} must clear the "
                "boundary, the known and sensed obstacles"
                + (" and the object disks at their means; set objects_as_obstacles = false to ignore objects"
                   if params.objects_as_obstacles else "") + ")")
        contact = self.robot_radius + self.object_radii[name]
        grasp = GraspCircle(belief.mean[target], contact, world.grasp_space, params.grasp_samples)
        joint = not belief.is_block_diagonal
        covariance = belief.covariance if joint else belief.marginal_cov(target)
        step = float(np.max(np.linalg.norm(np.asarray(self.inputs), axis=1)))
        model: BoundModel | None = None
        if step > 0:
            model = BoundModel(world, self.workspace.boundary_geometry, x0, belief, target, self.camera, step)
            bound = model.bound(params.epsilon, max_depth=params.max_depth)
        else:
            bound = LowerBound(0.0, 0, BoundStatus.FINITE, reason="no move in the input set: trivial bound")
        field = None
        if params.goal_field and bound.finite:
            field = GoalField(world.tree_space, belief.mean[target], contact, params.cell_size)
        search = TreeSearch(x0, covariance, np.asarray(belief.mean), target, joint, self.camera, world, params,
                            np.asarray(self.inputs), self.stay_index, grasp, np.random.default_rng(run_seed), t0,
                            bound=model if bound.finite else None, lower=bound.value if bound.finite else 0.0,
                            field=field)
        escalations = 0
        if not grasp.has_free_point:
            outcome = search.outcome
            outcome.stop_reason = "no_grasp_point"
        elif not bound.finite:
            outcome = search.outcome
            outcome.stop_reason = "lower_bound_infinite"
        else:
            budget = params.max_iterations
            outcome = search.run(budget)
            seeded = not params.geodesic_seeds
            tightened = False
            while (escalations < params.escalation_rounds
                   and (outcome.best < 0 or search.best_cost > params.escalate_gap * bound.value)):
                grafted = 0
                # the seeds join first (cheaper than a ×4 round when they close the gap)
                if not seeded:
                    seeded = True
                    grafted = self._graft_seeds(search, x0, belief, target, world)
                if grafted and search.best_cost <= (1.0 + params.gap_tolerance) * bound.value:
                    outcome.stop_reason = "within_bound"
                    break
                if outcome.stop_reason not in ("iterations", "time") and not grafted:
                    break
                if (not tightened and params.tighten_bound and not params.stop_at_first and model is not None
                        and outcome.best >= 0):
                    # before more budget: the bound may be the loose side (a real path is straight moves)
                    tightened = True
                    bound = model.tighten(params.epsilon, max_depth=params.max_depth, base=bound,
                                          max_seconds=params.tighten_seconds)
                    search.lower = bound.value
                    logger.info("lower bound tightened: %s", bound.reason)
                    if search.best_cost <= params.escalate_gap * bound.value:
                        break
                budget *= params.escalation_factor
                escalations += 1
                logger.info("escalating the tree budget to %d iterations (%s)", budget,
                            "nothing feasible yet" if outcome.best < 0 else
                            f"certified gap {search.best_cost / bound.value:.3f}")
                outcome = search.run(budget)
        if outcome.best >= 0:
            node = outcome.best
            status = PlanStatus.SUCCESS
        else:
            node = search.most_informative()
            if not grasp.has_free_point:
                status = PlanStatus.NO_GRASP_POINT
            elif not bound.finite:
                status = PlanStatus.NOT_LOCALISABLE
            else:
                status = PlanStatus.NO_INFORMATIVE_PATH
        branch = search.branch(node)
        waypoints = search.pos[branch]
        score = evaluate_path(waypoints, belief, target, self.camera, world.sight)
        if not np.isclose(score.cost, search.cost[node], rtol=1e-9, atol=1e-15):
            logger.warning("tree cost %.12g and exact re-score %.12g differ", search.cost[node], score.cost)
        grasp_point = grasp.nearest(waypoints[-1])
        if status is PlanStatus.SUCCESS and grasp_point is None:
            status = PlanStatus.NO_GRASP_POINT
        elapsed = time.perf_counter() - t0
        tree = None
        if return_tree:
            n = search.n
            tree = PlannerTree(search.pos[:n], search.parent[:n], search.depth[:n], search.cost[:n], search.det[:n])
        n_obj = belief.n_objects
        plan = InformativePlan(
            object_id=name,
            object_index=target,
            waypoints=waypoints,
            grasp_point=grasp_point,
            offline_means=np.broadcast_to(belief.mean, (waypoints.shape[0] + 1, n_obj, 2)),
            offline_covariances=score.covariances,
            target_covariances=score.covariances[:, 2 * target:2 * target + 2, 2 * target:2 * target + 2],
            dets=score.dets,
            cost=score.cost,
            log_det_cost=float(log_det_cost(score.dets)),
            epsilon=params.epsilon,
            status=status,
            iterations=outcome.iterations,
            nodes=search.n,
            expansions=outcome.expansions,
            time=elapsed,
            time_to_first=outcome.time_to_first,
            seed=run_seed,
            stop_reason=outcome.stop_reason,
            history=np.array(outcome.history, dtype=float).reshape(-1, 3),
            tree=tree,
            lower_bound=bound.value,
            min_horizon=bound.horizon,
            bound_reason=bound.reason,
            bound_time=bound.time,
            escalations=escalations,
        )
        logger.info("%s", plan.summary())
        return plan

    def _graft_seeds(self, search: TreeSearch, x0: np.ndarray, belief: Belief, target: int,
                     world: PlanningWorld) -> int:
        """Graft the geodesic seeds of :mod:`rip_opt.informative.geodesic` onto ``search``; how many took."""
        t0 = time.perf_counter()
        # with a correlated prior the other objects' readings inform the target too: seeds pass their views
        others = [] if belief.is_block_diagonal else [belief.mean[j] for j in range(belief.n_objects) if j != target]
        step = float(np.max(np.linalg.norm(np.asarray(self.inputs), axis=1)))
        before = search.n
        stays = 0 if self.stay_index is None else SEED_STAYS
        target_cost = (1.0 + self.params.gap_tolerance) * search.lower
        for margin in (COMFORT_MARGIN, SEED_MARGIN):
            # clear of the walls first; the tight seeds only when those do not reach the bound's tolerance
            paths = seed_paths(world.tree_space, x0, belief.mean[target], self.camera.sensing_range,
                               world.obstacle_geometries, step, others=others, margin=margin)
            for path in paths:
                search.graft(path, stays=stays)
            logger.info("grafted %d geodesic seed(s) with margin %g m, %d nodes so far, %.3f s", len(paths), margin,
                        search.n - before, time.perf_counter() - t0)
            if search.best_cost <= target_cost:
                break
        return search.n - before

    def _start(self, start: object) -> np.ndarray:
        arr = np.asarray(start, dtype=float).reshape(-1)
        if arr.shape not in ((2,), (3,)) or not np.all(np.isfinite(arr)):
            raise PlanningError(f"start must be a finite (x, y) or (x, y, psi), got {start!r}")
        return np.array(arr[:2])
