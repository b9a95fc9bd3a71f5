"""The mission runner: the paper's hybrid architecture executed in simulation (DESIGN §8).

Loop (:meth:`MissionRunner.run`): the symbolic controller issues an action; ``grasp(i)`` asks the
informative planner (tree, then the CasADi refinement) for waypoints, follows them with the reactive
controller (:mod:`rip_opt.sim.following`: camera readings fused at every waypoint, the three replanning
conditions of paper §VI-B), and finally drives to the grasp point ``x*`` and grasps when
``det Σ_i ≤ ε`` and the object is really within reach; ``release(i, ℓ)`` carries the combined disk to
the region's centroid (or, when the disk does not fit there, to a free spot that puts the object's centre
in the region), runs Fix mode (:mod:`rip_opt.sim.fix_mode`) when another movable object occupies
the release spot or stops the progress, and releases (the released object's position becomes known).
Every failure is reported to the symbolic controller, which tries another action or declares the task
infeasible.  The rooms: :mod:`rip_opt.sim.trace` records the trace, the belief snapshots and the
clearance; :mod:`rip_opt.sim.action_log` the action slots, planner calls, replans and executed word;
primitives return an :class:`~rip_opt.sim.outcome.Outcome` with a typed cause.

Reading choices (documented here, also in the closing notes):
* The camera reads at the waypoints only (paper §VI-B); the online filter evaluates ``R_i`` at the
  current mean (Assumption 1); the offline statistic for the check at waypoint ``w(k)`` is
  ``Σ_offline(k+1)``, the covariance the plan expected after measuring at ``w(k)``.
* Fix mode follows the paper's rearrangement run: the held object is put down at ``x**`` (off the
  path), the blocker is grasped (localised first if needed) and carried to ``x***``, then the held
  object is grasped again and the release resumes.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
from shapely.geometry import Point

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError, RipOptError, TaskInfeasible
from rip_opt.formulations.cbf_qp import FilterStatus
from rip_opt.formulations.info_refine import InfoRefineSolverCache
from rip_opt.informative import InformativePlan, InformativeTreePlanner
from rip_opt.informative.grasp import grasp_point
from rip_opt.informative.plan import PlanStatus
from rip_opt.params.mission import MissionParams, check_step_bound
from rip_opt.params.planner import TreePlannerParams
from rip_opt.reactive import ReactiveController, integrate_unicycle
from rip_opt.reactive.gripping import gripped_disk, held_object_center
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.sim.action_log import ActionLog
from rip_opt.sim.carry_route import carry_to
from rip_opt.sim.fix_mode import FixMode, MissionAborted
from rip_opt.sim.following import follow_plan
from rip_opt.sim.guided_approach import ROUTE_RESOLUTION, route_to_view
from rip_opt.sim.outcome import FailureKind, Outcome
from rip_opt.sim.placement import choose_release_spot
from rip_opt.sim.result import (
    ActionKind,
    ActionRecord,
    BrakeEvent,
    FixEvent,
    MissionResult,
    MissionStatus,
    PlanRecord,
    ReplanCondition,
    ReplanEvent,
)
from rip_opt.sim.routing import grid_route
from rip_opt.sim.sensing import SensorMemory, sensed_shapes
from rip_opt.sim.trace import TraceRecorder
from rip_opt.symbolic import SymbolicController
from rip_opt.symbolic.controller import Action
from rip_opt.world.geometry import SightChecker
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle
from rip_opt.world.workspace import FreeSpace

__all__ = ["MissionAborted", "MissionCollision", "MissionRunner", "MissionTimeout", "Outcome"]

logger = logging.getLogger(__name__)


class MissionTimeout(RipOptError):
    """The simulated-time limit of the mission was reached."""


class MissionCollision(RipOptError):
    """The robot or the carried object had negative clearance (the run stops there)."""


class _PlannerCannotStart(RipOptError):
    """Internal: the informative planner rejected every start it was asked with."""


class MissionRunner:
    """One simulated mission; owns all mutable state of the run (not shared, not global)."""

    def __init__(self, scenario: Scenario, seed: int = 0, params: MissionParams | None = None) -> None:
        self.scenario = scenario
        self.seed = int(seed)
        self.params = params or scenario.mission
        check_step_bound(self.params, scenario.robot.radius, scenario.robot.v_max)
        self.rng = np.random.default_rng(self.seed)
        robot = scenario.robot
        self.robot = robot
        self.camera = Camera.for_robot(robot)
        self.belief = Belief.from_scenario(scenario)
        self.names = scenario.object_names
        self.radii = np.array([o.radius for o in scenario.objects])
        self.true_positions = np.array([o.true_position for o in scenario.objects], dtype=float)
        self.pose = np.array(robot.start_pose, dtype=float)
        self.time = 0.0
        self.holding: int | None = None
        cparams = scenario.controller
        self.controller = ReactiveController.from_robot(scenario.workspace, robot, cparams)
        self.memory = SensorMemory(scenario, cparams.n_rays, robot.sensing_range)
        self.truth_sight = SightChecker([o.geometry for o in scenario.all_obstacles])
        self.refine_cache: InfoRefineSolverCache | None = None
        self.range_limit: dict[int, float] = {}
        # Waypoints are planned for the disk the reactive field steers (radius grown by its margin), so the
        # field can reach every waypoint the planner returns.
        self._plan_radius = scenario.planning_radius
        self.log = ActionLog()
        self.fixes: list[FixEvent] = []
        self.notes: list[str] = []
        self.brakes: list[BrakeEvent] = []
        self.path_length = 0.0
        self.filter_interventions = 0
        self.filter_failures = 0
        self.fix = FixMode(self)
        self.symbolic: SymbolicController | None = None
        self.recorder = TraceRecorder(self.names, self.radii, robot.radius, scenario.workspace.boundary_geometry,
                                      [o.name for o in scenario.all_obstacles],
                                      [o.geometry for o in scenario.all_obstacles])
        self.recorder.record(self.time, self.pose, self.log.current, self.holding, self.true_positions)
        self.recorder.snapshot_belief(self.time, self.belief)

    @property
    def replans(self) -> list[ReplanEvent]:
        return self.log.replans

    @property
    def min_clearance(self) -> dict[str, float]:
        return self.recorder.min_clearance

    # ------------------------------------------------------------------ sensing and motion
    def _movable_view(self) -> tuple[np.ndarray, np.ndarray]:
        keep = [j for j in range(len(self.names)) if j != self.holding]
        return self.true_positions[keep], self.radii[keep]

    def _sense(self) -> SensedWorld:
        centers, radii = self._movable_view()
        return self.memory.observe(self.pose, centers, radii)

    def _apply(self, v: float, omega: float) -> None:
        dt = self.params.dt
        new_pose = integrate_unicycle(self.pose, (v, omega), dt)
        new_pose[2] = math.atan2(math.sin(new_pose[2]), math.cos(new_pose[2]))
        self.path_length += float(np.linalg.norm(new_pose[:2] - self.pose[:2]))
        self.pose = new_pose
        self.time += dt
        if self.holding is not None:
            self.true_positions[self.holding] = held_object_center(self.pose, self.robot.radius,
                                                                 float(self.radii[self.holding]))
        hit = self.recorder.record(self.time, self.pose, self.log.current, self.holding, self.true_positions)
        if hit is not None:
            raise MissionCollision(hit.describe())
        if self.time > self.params.time_limit:
            raise MissionTimeout(f"the simulated-time limit of {self.params.time_limit:.0f} s was reached")

    def _controlled_point(self) -> np.ndarray:
        if self.holding is None:
            return self.pose[:2].copy()
        return gripped_disk(self.pose, self.robot.radius, float(self.radii[self.holding]))[0]

    def drive(self, targets: np.ndarray, tolerance: float | None = None, stall_time: float | None = None,
              max_time: float | None = None, law: str = "field") -> Outcome:
        """Follow ``targets`` (one point or a list) with the reactive controller until arrived or stuck."""
        targets = np.asarray(targets, dtype=float).reshape(-1, 2)
        tol = self.scenario.controller.arrive_tolerance if tolerance is None else tolerance
        stall_time = self.params.stall_time if stall_time is None else stall_time
        max_time = self.params.max_drive_time if max_time is None else max_time
        holding = None if self.holding is None else float(self.radii[self.holding])
        start = self.time
        best = math.inf
        best_time = self.time
        goal = targets[-1]
        # Progress is the length still to go along the targets: ‖p − t_j‖ + Σ_{k ≥ j} ‖t_{k+1} − t_k‖ for
        # the target j the controller tracks now (a route may first lead away from its goal).
        legs = np.r_[np.cumsum(np.linalg.norm(np.diff(targets, axis=0), axis=1)[::-1])[::-1], 0.0]
        index = 0
        while True:
            point = self._controlled_point()
            dist = float(np.linalg.norm(point - goal))
            if dist <= tol:
                return Outcome.success()
            to_go = float(np.linalg.norm(point - targets[index])) + float(legs[index])
            if to_go < best - 0.05:
                best, best_time = to_go, self.time
            if self.time - best_time > stall_time:
                return Outcome.failure(FailureKind.STALLED,
                                       f"no progress toward ({goal[0]:.2f}, {goal[1]:.2f}) for {stall_time:.0f} s "
                                       f"(stopped {dist:.2f} m away)")
            if self.time - start > max_time:
                return Outcome.failure(FailureKind.DRIVE_TIME_LIMIT,
                                       f"did not reach ({goal[0]:.2f}, {goal[1]:.2f}) within {max_time:.0f} s")
            sensed = self._sense()
            step = self.controller.step(self.pose, sensed, targets, holding, law=law)
            index = step.waypoint_index
            if step.filter_active:
                self.filter_interventions += 1
            if step.braked:
                self.filter_failures += 1
                self.brakes.append(BrakeEvent(self.time, (float(self.pose[0]), float(self.pose[1])),
                                              FilterStatus(step.filter_status)))
            if step.arrived:
                return Outcome.success()
            self._apply(float(step.command[0]), float(step.command[1]))

    def drive_routed(self, goal: np.ndarray, accept_within: float = 0.0) -> Outcome:
        """:meth:`drive` to ``goal``; a stall within ``accept_within`` of it counts as arrived; a stall
        farther away follows a global grid route through the known and sensed map (other objects at
        their estimated disks) and tries again (:mod:`rip_opt.sim.routing`)."""
        first = self.drive(goal)
        if first.ok:
            return first
        if np.linalg.norm(self._controlled_point() - np.asarray(goal, dtype=float)) <= accept_within:
            return Outcome.success()
        cp = self.scenario.controller
        # The route must leave the room the safety filter keeps (its margin), plus a little slack.
        if self.holding is None:
            body = self.robot.radius + max(cp.margin, cp.lookahead) + self.params.route_slack
        else:
            body = self.robot.radius + float(self.radii[self.holding]) + cp.margin + self.params.route_slack
        others = [CircleObstacle(f"estimate of {self.names[j]}", tuple(self.belief.mean[j]), float(self.radii[j]))
                  for j in range(len(self.names)) if j != self.holding]
        free = self.scenario.workspace.free_space(body, [*self.memory.planning_obstacles(), *others])
        route = grid_route(free, self._controlled_point(), np.asarray(goal, dtype=float))
        if route is None:  # a door only a little wider than the disk needs a finer grid
            route = grid_route(free, self._controlled_point(), np.asarray(goal, dtype=float),
                               resolution=ROUTE_RESOLUTION)
        if route is None and self.holding is not None:  # the circumscribed disk does not fit: plan the footprint
            return self._carry_footprint(goal, first)
        if route is None:
            return Outcome.failure(FailureKind.NO_ROUTE, f"{first.reason}; no route around the obstacles known so far")
        self.notes.append(f"t={self.time:.1f} s: drive stalled ({first.reason}); "
                          f"following a {len(route)}-waypoint route")
        # Along a route that is free in the map, a go-to-point input filtered by the CBF-QP is enough;
        # the filter keeps the robot safe where the field's separation assumptions break.
        second = self.drive(route, law="direct")
        if second.ok:
            return second
        assert second.cause is not None
        if self.holding is not None:
            return self._carry_footprint(goal, second)
        return Outcome.failure(second.cause, f"{first.reason}; the detour failed too: {second.reason}")

    def _carry_footprint(self, goal: np.ndarray, failed: Outcome) -> Outcome:
        """Fallback while carrying: a route for the real footprint with its heading (:mod:`rip_opt.sim.carry_route`)."""
        outcome = carry_to(self, np.asarray(goal, dtype=float), self.scenario.controller.arrive_tolerance)
        if outcome.ok:
            return outcome
        assert outcome.cause is not None
        return Outcome.failure(outcome.cause, f"{failed.reason}; {outcome.reason}")

    def turn_towards(self, point: np.ndarray, tolerance: float = 0.05, max_time: float = 20.0) -> None:
        """Rotate in place until the heading points at ``point``."""
        start = self.time
        while self.time - start < max_time:
            delta = np.asarray(point, dtype=float) - self.pose[:2]
            err = math.atan2(delta[1], delta[0]) - self.pose[2]
            err = math.atan2(math.sin(err), math.cos(err))
            if abs(err) < tolerance:
                return
            omega = float(np.clip(2.0 * err, -self.robot.omega_max, self.robot.omega_max))
            self._apply(0.0, omega)

    # ------------------------------------------------------------------ planning
    def correlated_with(self, obj: int) -> list[int]:
        """``obj`` and the objects whose prior is correlated with it in the online belief (a nonzero
        cross-covariance block): those whose readings the planner counts on to localise ``obj``."""
        cov = self.belief.covariance
        rows = slice(2 * obj, 2 * obj + 2)
        return [obj] + [j for j in range(len(self.names))
                        if j != obj and np.any(cov[rows, 2 * j:2 * j + 2] != 0.0)]

    def _range_limit(self, obj: int) -> tuple[float, int] | None:
        """The shortest range limit (condition (i)) among ``obj`` and the objects correlated with it, and whose."""
        limits = [(self.range_limit[j], j) for j in self.correlated_with(obj) if j in self.range_limit]
        return min(limits) if limits else None

    def _planning_camera(self, obj: int) -> Camera:
        """The camera the planner assumes for ``obj``: the real one, with its range shortened below every
        distance (to the estimate) from which ``obj``, or an object correlated with it whose reading the plan
        counted on, was expected but not seen (condition (i)).  One range serves every object of the plan,
        so a limit learnt on a correlated object shortens it for the target too: conservative, and the
        plan no longer expects the reading that did not come."""
        found = self._range_limit(obj)
        if found is None or found[0] >= self.camera.sensing_range:
            return self.camera
        return Camera(max(found[0], 1e-3), self.camera.sigma0, self.camera.kappa)

    def _assumptions(self, obj: int) -> str:
        """What a planner's verdict on ``obj`` rests on beyond the map: the grown disk, a shortened range."""
        notes = []
        if self._plan_radius > self.robot.radius:
            notes.append(f"for the planning disk of radius {self._plan_radius:g} m = robot radius "
                         f"{self.robot.radius:g} + controller field_margin "
                         f"{self.scenario.controller.field_margin:g} (a smaller field_margin opens narrower gaps)")
        camera = self._planning_camera(obj)
        found = self._range_limit(obj)
        if camera.sensing_range < self.camera.sensing_range and found is not None:
            notes.append(f"with the sensing range assumed {camera.sensing_range:.2f} m instead of "
                         f"{self.camera.sensing_range:g} m, because {self.names[found[1]]} was not seen from closer "
                         "than that to its estimate: the prior may be wrong (widen prior_cov or lengthen "
                         "sensing_range)")
        estimate = Point(*self.belief.mean[obj])
        near = [o.name for o in self.memory.planning_obstacles()
                if o.geometry.distance(estimate) <= self.camera.sensing_range]
        if near:
            notes.append(f"with the obstacles sensed on the way within sensing range of its estimate "
                         f"({', '.join(near)}), which may block sight of it or access to it")
        return "; " + "; ".join(notes) if notes else ""

    def _planner(self, obj: int, params: TreePlannerParams | None = None,
                 radius: float | None = None) -> InformativeTreePlanner:
        return InformativeTreePlanner(
            self.scenario.workspace, self._planning_camera(obj),
            params if params is not None else self.scenario.planner,
            robot_radius=self._plan_radius if radius is None else radius,
            object_radii={o.name: o.radius for o in self.scenario.objects},
            sensed_obstacles=self.memory.planning_obstacles())

    def plan_for(self, obj: int) -> InformativePlan:
        """Tree (then refinement) plan for object ``obj`` from the current pose and online belief.

        The planner is asked with the field's disk and the objects as obstacles; when the robot stands
        where that start is not free (an estimate moved onto it, or it was pushed close to an obstacle),
        it is asked again without the objects, then with the robot's true radius.  Raises
        ``_PlannerCannotStart`` when every start is rejected.
        """
        seed = int(self.rng.integers(2**31 - 1))
        base = self.scenario.planner
        relaxed = dataclasses.replace(base, objects_as_obstacles=False)
        attempts = ((base, self._plan_radius), (relaxed, self._plan_radius), (relaxed, self.robot.radius))
        error = ""
        for params, radius in attempts:
            planner = self._planner(obj, params, radius)
            try:
                plan = planner.plan(self.pose, self.belief, obj, seed=seed)
            except PlanningError as exc:
                error = str(exc)
                continue
            break
        else:
            raise _PlannerCannotStart(f"the informative planner cannot start here: {error}")
        tree_cost, tree_time = plan.cost, plan.time
        refine_status, refine_time = "disabled", 0.0
        if plan.succeeded and self.scenario.refine.enabled and plan.waypoints.shape[0] > 2:
            plan, refine_status, refine_time = self._refine(planner, plan)
        self.log.plans.append(PlanRecord(
            time=self.time, object=self.names[obj], status=PlanStatus(plan.status), source=plan.source,
            n_waypoints=int(plan.waypoints.shape[0]), tree_cost=float(tree_cost), final_cost=float(plan.cost),
            tree_time=float(tree_time), refine_status=refine_status, refine_time=refine_time,
            iterations=plan.iterations, nodes=plan.nodes))
        self.recorder.planned_path(self.time, plan.waypoints)
        return plan

    def _refine(self, planner: InformativeTreePlanner, plan: InformativePlan) -> tuple[InformativePlan, str, float]:
        """The planner's own refinement of its plan (its map, camera, radii and obstacle setting); the
        status is IPOPT's, or the refinement's outcome when IPOPT did not run."""
        t0 = time.perf_counter()
        try:
            if self.refine_cache is None:
                self.refine_cache = InfoRefineSolverCache()
            refined = planner.refine(plan, self.belief, params=self.scenario.refine, cache=self.refine_cache)
        except RipOptError as exc:
            self.notes.append(f"refinement failed ({exc}); the tree plan was used")
            return plan, "error", time.perf_counter() - t0
        record = refined.refinement
        if record is None:
            status = refined.source
        else:
            status = record.ipopt_status.value if record.ipopt_status is not None else record.outcome.value
        return refined, status, time.perf_counter() - t0

    # ------------------------------------------------------------------ actions
    def measure(self) -> set[int]:
        """Camera readings from the current pose fused into the online belief; returns who was seen."""
        readings = self.camera.measure(self.pose, self.true_positions, self.truth_sight, self.rng)
        if self.holding is not None:
            readings = tuple(m for m in readings if m.object_index != self.holding)
        self.belief = self.belief.update(readings, self.camera)
        self.recorder.snapshot_belief(self.time, self.belief)
        return {m.object_index for m in readings}

    def grasp(self, obj: int) -> Outcome:
        """``GraspObject(i)``: localise (informative waypoints, replanning) then grasp if really there."""
        if self.holding is not None:
            return Outcome.failure(FailureKind.ALREADY_HOLDING, f"the gripper already holds {self.names[self.holding]}")
        name = self.names[obj]
        eps = self.scenario.planner.epsilon
        replans = 0
        guided = False
        while True:
            if self.belief.marginal_det(obj) <= eps:
                break
            try:
                plan = self.plan_for(obj)
            except _PlannerCannotStart as exc:
                return Outcome.failure(FailureKind.PLANNER_CANNOT_START, str(exc))
            if not plan.succeeded and plan.status != PlanStatus.NO_GRASP_POINT and not guided:
                guided = True  # once per grasp: a map route to where the object is in view, then a new tree
                if route_to_view(self, obj).ok:
                    continue
            if not plan.succeeded:
                cause = (FailureKind.NO_GRASP_POINT if plan.status == PlanStatus.NO_GRASP_POINT
                         else FailureKind.NO_INFORMATIVE_PATH)
                status = PlanStatus(plan.status)
                return Outcome.failure(cause, f"no informative path for {name}: {status.explanation} "
                                              f"({status.value}: {plan.stop_reason}){self._assumptions(obj)}")
            followed = follow_plan(self, plan, obj)
            if followed.condition is None and self.belief.marginal_det(obj) <= eps:
                break
            condition, detail = followed.condition, followed.detail
            if condition is None:
                condition = ReplanCondition.UNCERTAINTY
                detail = f"det Σ = {self.belief.marginal_det(obj):.2e} > ε after the plan"
            event = ReplanEvent(self.time, name, condition, followed.index, (float(self.pose[0]), float(self.pose[1])),
                                detail)
            self.log.replans.append(event)
            replans += 1
            if self.belief.marginal_det(obj) <= eps:
                break  # localised on the way: go and grasp it (the replanning event stays in the log)
            if replans > self.params.max_replans:
                return Outcome.failure(FailureKind.NOT_LOCALISED,
                                       f"{name} was not localised after {replans - 1} replans; "
                                       f"last: ({condition.value}) {detail}")
        return self._approach_and_grasp(obj)

    def grasp_free_space(self) -> FreeSpace:
        """Free space of the robot disk in the known and sensed map (grasp points, Fix spots)."""
        return self.scenario.workspace.free_space(self.robot.radius, self.memory.planning_obstacles())

    def _approach_and_grasp(self, obj: int) -> Outcome:
        """Drive to ``x*`` around the estimate, face it, read the camera at close range and re-aim.

        The close-range reading (σ = σ0 + κ(r + ρ)) refines the estimate; when it moves the mean by more
        than ``reaim_distance`` the grasp point is recomputed and approached again (at most
        ``max_reaims`` times).  Then the grasp succeeds iff ``det Σ_i ≤ ε`` and the true object is
        within ``grasp_tolerance`` of the gripper's contact point.
        """
        name = self.names[obj]
        contact = self.robot.radius + float(self.radii[obj])
        for _ in range(self.params.max_reaims + 1):
            mean = self.belief.marginal_mean(obj)
            target = grasp_point(mean, contact, self.pose[:2], self.grasp_free_space())
            if target is None:
                return Outcome.failure(FailureKind.NO_GRASP_POINT,
                                       f"no collision-free grasp point around the estimate of {name}")
            reached = self.drive_routed(target, accept_within=self.params.grasp_tolerance)
            if not reached.ok and np.linalg.norm(self.pose[:2] - target) > contact + self.params.grasp_tolerance:
                return Outcome.failure(FailureKind.GRASP_POINT_UNREACHABLE,
                                       f"could not reach the grasp point of {name}: {reached.reason}")
            self.turn_towards(mean)
            self.measure()
            if np.linalg.norm(self.belief.marginal_mean(obj) - mean) <= self.params.reaim_distance:
                break
        mean = self.belief.marginal_mean(obj)
        self.turn_towards(mean)
        gripper = held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
        miss = float(np.linalg.norm(self.true_positions[obj] - gripper))
        det = self.belief.marginal_det(obj)
        sigma = self.belief.marginal_cov(obj)
        err = self.true_positions[obj] - mean
        inside = bool(err @ np.linalg.solve(sigma, err) <= 9.0)
        if det > self.scenario.planner.epsilon:
            return Outcome.failure(FailureKind.NOT_LOCALISED, f"{name} is not localised (det Σ = {det:.2e} > ε)",
                                   det, inside)
        if miss > self.params.grasp_tolerance:
            # The robot only observes that the gripper closed on nothing; the true miss is for the log.
            logger.debug("grasp of %s missed: true centre %.3f m from the gripper (tolerance %.3f m)",
                         name, miss, self.params.grasp_tolerance)
            return Outcome.failure(FailureKind.OUT_OF_REACH,
                                   f"{name} was not found at its estimate ({mean[0]:.2f}, {mean[1]:.2f}): the "
                                   f"gripper closed on nothing at the grasp point (det Σ = {det:.2e})", det, inside)
        self.holding = obj
        self.true_positions[obj] = gripper
        self.belief = self.belief.with_known_position(obj, gripper, self.params.released_floor)
        self.recorder.snapshot_belief(self.time, self.belief)
        return Outcome.success(det, inside)

    def put_down(self) -> None:
        """Open the gripper (the object's position becomes known) and back off ``backoff_distance``."""
        obj = self.holding
        assert obj is not None
        self.holding = None
        self.belief = self.belief.with_known_position(obj, self.true_positions[obj], self.params.released_floor)
        self.recorder.snapshot_belief(self.time, self.belief)
        # Back off so the released object is not in contact with the robot.
        for _ in range(int(self.params.backoff_distance / (0.5 * self.robot.v_max * self.params.dt)) + 1):
            self._apply(-0.5 * self.robot.v_max, 0.0)

    def release(self, obj: int, region: str) -> Outcome:
        """``ReleaseObject(i, ℓ)``: carry the combined disk to the region, Fix mode if blocked.

        The goal is the region's centroid when the combined disk fits there in the known and sensed map,
        else a free spot of the region for the object's centre (:func:`~rip_opt.sim.placement.choose_release_spot`);
        a drive that fails is retried once at a new spot when the map has changed meanwhile.  A drive
        that fails with the object's centre already in ℓ and its disk free releases there.  On arrival
        the robot turns in place when that brings the object's centre into ℓ (:meth:`settle_in_region`).
        """
        if self.holding != obj:
            return Outcome.failure(FailureKind.NOT_HELD, f"{self.names[obj]} is not held")
        name = self.names[obj]
        goal = self._release_goal(obj, region)
        if goal is None:
            return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                   f"no free spot in {region} fits {name} (known and sensed obstacles, "
                                   f"other objects' estimates)")
        fixes = 0
        respots = 0
        while True:
            if self.fix.released_at is not None:
                goal, self.fix.released_at = self.fix.released_at, None
                outcome = self.drive_routed(goal)
                if not outcome.ok and not self.settle_in_region(obj, region):
                    return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                           f"release of {name} in {region} failed: {outcome.reason}")
                break
            blocker = self.fix.blocker_at(obj, goal)
            if blocker is None:
                outcome = self.drive_routed(goal)
                if outcome.ok or self.settle_in_region(obj, region):
                    break
                blocker = self.fix.nearest_object(obj, within=self.params.blocker_distance)
                if blocker is None:
                    again = self._release_goal(obj, region, prefer_centroid=False) if respots < 1 else None
                    if again is not None and np.linalg.norm(again - goal) > 0.05:
                        respots += 1
                        self.notes.append(f"t={self.time:.1f} s: release of {name} in {region} blocked "
                                          f"({outcome.reason}); trying another spot of {region}")
                        goal = again
                        continue
                    if respots < 1 and again is None:  # what the drive met leaves no spot of the region
                        return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                               f"no free spot in {region} fits {name} with what was sensed on the "
                                               f"way (the drive stopped: {outcome.reason})")
                    return Outcome.failure(FailureKind.RELEASE_BLOCKED,
                                           f"release of {name} in {region} failed: {outcome.reason}")
                reason = f"{self.names[blocker]} stops the progress ({outcome.reason})"
            else:
                reason = f"{self.names[blocker]} occupies the release spot in {region}"
            fixes += 1
            if fixes > self.params.max_fixes:
                return Outcome.failure(FailureKind.FIX_EXHAUSTED,
                                       f"Fix mode could not clear the way for {name} to {region}")
            fixed = self.fix.run(obj, blocker, goal, reason, region)
            if not fixed.ok:
                assert fixed.cause is not None
                return Outcome.failure(fixed.cause, f"Fix mode failed: {fixed.reason}")
        # The release is the letter {release(i, ℓ)} only if the object's centre really ends in ℓ.
        if not self.settle_in_region(obj, region):
            centre = held_object_center(self.pose, self.robot.radius, float(self.radii[obj]))
            return Outcome.failure(FailureKind.NOT_IN_REGION,
                                   f"{name} would be released at ({centre[0]:.2f}, {centre[1]:.2f}), "
                                   f"outside {region}")
        self.put_down()
        return Outcome.success()

    def _release_goal(self, obj: int, region: str, prefer_centroid: bool = True) -> np.ndarray | None:
        """The centroid of ``region`` if the combined disk fits there (known and sensed obstacles; other
        objects are Fix mode's business), else a free spot of the region for the object, or None."""
        geometry = self.scenario.workspace.region(region)
        rho = float(self.radii[obj])
        free = self.grasp_free_space()
        if prefer_centroid:
            centroid = np.asarray(geometry.centroid, dtype=float)
            if bool(free.contains(centroid)[0]) and float(free.clearance(centroid)[0]) >= rho:
                return centroid
        others = [j for j in range(len(self.names)) if j != obj]
        return choose_release_spot(free, geometry.geometry, self.pose[:2], [self.belief.mean[j] for j in others],
                                   [float(self.radii[j]) for j in others], rho, self.rng)

    def settle_in_region(self, obj: int, region: str, margin: float = 0.02) -> bool:
        """True when the held object's centre is in ``region`` with its disk free, turning in place first if needed.

        The centre while turning is ``x + (r + ρ) e(ψ)`` with ``x`` fixed; the heading chosen is the one
        nearest the current among 72 whose centre lies in the region shrunk by ``margin``, such that the
        object's disk stays free (known and sensed obstacles, other objects' estimates) at every 5° of
        the turn.
        """
        geometry = self.scenario.workspace.region(region).geometry
        rho = float(self.radii[obj])
        reach = self.robot.radius + rho
        others = [CircleObstacle(f"estimate of {self.names[j]}", tuple(self.belief.mean[j]), float(self.radii[j]))
                  for j in range(len(self.names)) if j != obj]
        free = self.scenario.workspace.free_space(rho, [*self.memory.planning_obstacles(), *others])
        x, psi = self.pose[:2].copy(), float(self.pose[2])
        centre = x + reach * np.array([math.cos(psi), math.sin(psi)])
        if geometry.covers(Point(float(centre[0]), float(centre[1]))) and bool(free.contains(centre)[0]):
            return True
        inside = geometry.buffer(-margin)
        if inside.is_empty:  # narrower than twice the margin
            inside = geometry
        step = math.radians(5.0)
        for k in sorted(range(-36, 37), key=abs):
            if k == 0:
                continue
            target = psi + k * step
            arc = psi + np.linspace(0.0, k * step, abs(k) + 1)
            path = x + reach * np.column_stack([np.cos(arc), np.sin(arc)])
            if not inside.contains(Point(float(path[-1, 0]), float(path[-1, 1]))) or not np.all(free.contains(path)):
                continue
            self.turn_towards(x + np.array([math.cos(target), math.sin(target)]), tolerance=0.02)
            now = held_object_center(self.pose, self.robot.radius, rho)
            return bool(geometry.covers(Point(float(now[0]), float(now[1]))))
        return False

    # ------------------------------------------------------------------ the mission
    def run(self) -> MissionResult:
        """Run the mission to its end (module docstring); never raises our own errors."""
        wall0 = time.perf_counter()
        status, reason = MissionStatus.ERROR, ""
        failures: list[str] = []
        try:
            symbolic = SymbolicController(self.scenario.task, self.names, self.scenario.region_names)
            self.symbolic = symbolic
        except TaskInfeasible as exc:
            return self._result(MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}", wall0)
        except RipOptError as exc:
            return self._result(MissionStatus.INVALID_TASK, f"the task cannot be used: {exc}", wall0)
        try:
            while True:
                if symbolic.is_satisfied(self.params.n_cycles):
                    status, reason = MissionStatus.SUCCESS, "the task is satisfied"
                    break
                action = symbolic.next_action()
                if action is None:
                    status, reason = MissionStatus.SUCCESS, "the task is satisfied"
                    break
                outcome = self._execute(action)
                if outcome.ok:
                    self.log.letter(self.time, action.letter, self.log.last_index, fix=False)
                    symbolic.report_success(action)
                else:
                    logger.info("action %s failed: %s", action.atom, outcome.reason)
                    failures.append(f"{action.atom} at t={self.time:.1f} s: {outcome.reason}")
                    symbolic.report_failure(action)
        except TaskInfeasible as exc:
            status, reason = MissionStatus.INFEASIBLE, f"the task cannot be done: {exc}" + (
                f" (failed: {'; '.join(failures)})" if failures else "")
        except MissionCollision as exc:
            status, reason = MissionStatus.COLLISION, f"collision: {exc}"
        except MissionTimeout as exc:
            status, reason = MissionStatus.TIMEOUT, str(exc)
        except MissionAborted as exc:
            status, reason = MissionStatus.ABORTED, str(exc)
        except RipOptError as exc:
            status, reason = MissionStatus.ERROR, f"{type(exc).__name__}: {exc}"
        if status is MissionStatus.SUCCESS and not symbolic.word_accepted(self.params.n_cycles):
            status = MissionStatus.WORD_REJECTED
            reason = ("the controller's plan is done but the task's automaton does not accept the executed word "
                      + " ".join(str(w) for w in self.log.word))
        return self._result(status, reason, wall0)

    def _execute(self, action: Action) -> Outcome:
        obj = self.names.index(action.obj)
        index = self.log.begin()
        start_time = self.time
        mark = self.log.mark()
        if action.kind == "grasp":
            outcome = self.grasp(obj)
            self.log.end(index, self.log.grasp_record(index, action.atom, action.obj, start_time, self.time, outcome,
                                                      mark, fix=False))
        else:
            region = str(action.region)
            outcome = self.release(obj, region)
            self.log.end(index, ActionRecord(index, action.atom, ActionKind.RELEASE, action.obj, region,
                                             start_time, self.time, outcome.ok, outcome.reason))
        if not outcome.ok:
            self.log.failed(outcome)
        return outcome

    def _result(self, status: MissionStatus, reason: str, wall0: float) -> MissionResult:
        collision = self.recorder.collision
        if collision is not None and status is not MissionStatus.COLLISION:
            status, reason = MissionStatus.COLLISION, f"collision: {collision.describe()} (then: {reason})"
        return MissionResult(
            scenario=self.scenario.name, seed=self.seed, success=status is MissionStatus.SUCCESS, status=status,
            reason=reason, actions=self.log.records(), replans=tuple(self.log.replans), fixes=tuple(self.fixes),
            min_clearance=dict(self.recorder.min_clearance), path_length=self.path_length, sim_time=self.time,
            wall_time=time.perf_counter() - wall0, trace=self.recorder.trace(sensed_shapes(self.memory)),
            filter_interventions=self.filter_interventions, filter_failures=self.filter_failures,
            notes=tuple(self.notes), word=tuple(self.log.word), collision=collision, brakes=tuple(self.brakes),
            causes=tuple(self.log.causes), task=self.scenario.task)
