"""The mission runner: the paper's hybrid architecture executed in simulation (DESIGN §8).

Loop: the symbolic controller issues an action; ``grasp(i)`` asks the informative planner (tree, then
the CasADi refinement) for waypoints, follows them with the reactive controller, fuses the camera's
readings at every waypoint into the online belief, checks the three replanning conditions (paper §VI-B)
and finally drives to the grasp point ``x*`` and grasps when ``det Σ_i ≤ ε`` and the object is really
within reach; ``release(i, ℓ)`` carries the combined disk to the region's centroid, runs **Fix mode**
when another movable object occupies the release spot or stops the progress, and releases (the
released object's position becomes known).  Every failure is reported to the symbolic controller,
which tries another action or declares the task infeasible.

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
from dataclasses import dataclass

import numpy as np

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError, RipOptError, TaskInfeasible
from rip_opt.formulations.info_refine import InfoRefineSolverCache
from rip_opt.informative import InformativePlan, InformativeTreePlanner
from rip_opt.informative.grasp import grasp_point
from rip_opt.informative.refine import refine
from rip_opt.params.mission import MissionParams
from rip_opt.reactive import ReactiveController, integrate_unicycle
from rip_opt.reactive.gripping import gripped_disk, held_object_center
from rip_opt.reactive.replanning import check_replanning
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.sim.placement import choose_out_of_way_spot
from rip_opt.sim.result import ActionRecord, FixEvent, MissionResult, PlanRecord, ReplanEvent, Trace
from rip_opt.sim.routing import grid_route
from rip_opt.sim.sensing import SensorMemory, sensed_shapes
from rip_opt.symbolic import SymbolicController
from rip_opt.world.geometry import SightChecker, disk_clearances
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import CircleObstacle
from rip_opt.world.workspace import FreeSpace

logger = logging.getLogger(__name__)


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    if isinstance(value, np.ndarray):
        return np.array2string(value, precision=2)
    return str(value)


class MissionAborted(RipOptError):
    """The simulated robot ended in a state the symbolic controller cannot know (e.g. lost its object)."""


class MissionTimeout(RipOptError):
    """The simulated-time limit of the mission was reached."""


@dataclass(frozen=True)
class Outcome:
    """Result of one primitive (drive, grasp, release): success and the reason when it failed."""

    ok: bool
    reason: str = ""


class MissionRunner:
    """One simulated mission; owns all mutable state of the run (not shared, not global)."""

    def __init__(self, scenario: Scenario, seed: int = 0, params: MissionParams | None = None) -> None:
        self.scenario = scenario
        self.seed = int(seed)
        self.params = params or scenario.mission
        self.rng = np.random.default_rng(self.seed)
        robot = scenario.robot
        self.robot = robot
        self.camera = Camera.for_robot(robot)
        self.belief = Belief.from_objects(scenario.objects)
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
        self._range_limit: dict[int, float] = {}
        # Waypoints are planned for the disk the reactive field steers (radius grown by its margin), so the
        # field can reach every waypoint the planner returns.
        self._plan_radius = robot.radius + cparams.field_margin
        self._last_grasp_stats: tuple[float | None, bool | None] = (None, None)
        # Logs and statistics.
        self.actions: list[ActionRecord | None] = []  # slots reserved when an action starts
        self.replans: list[ReplanEvent] = []
        self.fixes: list[FixEvent] = []
        self.notes: list[str] = []
        self.min_clearance: dict[str, float] = {}
        self.path_length = 0.0
        self.filter_interventions = 0
        self.filter_failures = 0
        self._current_action = -1
        self._plan_records: list[PlanRecord] = []
        self._replan_buffer: list[ReplanEvent] = []
        self._trace_t: list[float] = []
        self._trace_pose: list[np.ndarray] = []
        self._trace_action: list[int] = []
        self._trace_hold: list[int] = []
        self._trace_obj: list[np.ndarray] = []
        self._belief_t: list[float] = []
        self._belief_mean: list[np.ndarray] = []
        self._belief_cov: list[np.ndarray] = []
        self._planned_paths: list[tuple[float, np.ndarray]] = []
        self._obstacle_names = [o.name for o in scenario.all_obstacles]
        self._obstacle_geoms = [o.geometry for o in scenario.all_obstacles]
        self._boundary = scenario.workspace.boundary_geometry
        self._record()
        self._snapshot_belief()

    # ------------------------------------------------------------------ bookkeeping
    def _record(self) -> None:
        self._trace_t.append(self.time)
        self._trace_pose.append(self.pose.copy())
        self._trace_action.append(self._current_action)
        self._trace_hold.append(-1 if self.holding is None else self.holding)
        self._trace_obj.append(self.true_positions.copy())

    def _snapshot_belief(self) -> None:
        self._belief_t.append(self.time)
        self._belief_mean.append(np.array(self.belief.mean))
        self._belief_cov.append(np.array(self.belief.covariance))

    def _update_clearance(self) -> None:
        """Exact clearance of the robot disk (and the held object) to every true obstacle and object."""
        bodies = [(self.pose[:2], self.robot.radius)]
        if self.holding is not None:
            bodies.append((self.true_positions[self.holding], float(self.radii[self.holding])))
        for center, radius in bodies:
            wall, per_obstacle = disk_clearances(center, radius, self._boundary, self._obstacle_geoms)
            self._keep_min("boundary", wall)
            for name, value in zip(self._obstacle_names, per_obstacle, strict=True):
                self._keep_min(name, float(value))
            for j, name in enumerate(self.names):
                if j == self.holding:
                    continue
                gap = float(np.linalg.norm(self.true_positions[j] - center)) - self.radii[j] - radius
                self._keep_min(name, gap)

    def _begin_action(self) -> int:
        """Reserve the log slot of an action that starts now; the trace points at it while it runs."""
        index = len(self.actions)
        self.actions.append(None)
        self._current_action = index
        return index

    def _end_action(self, index: int, record: ActionRecord) -> None:
        """Fill the slot of a finished action; the trace goes back to the action that contains it."""
        self.actions[index] = record
        enclosing = [k for k, a in enumerate(self.actions) if a is None]
        self._current_action = enclosing[-1] if enclosing else -1

    def _keep_min(self, name: str, value: float) -> None:
        if value < self.min_clearance.get(name, math.inf):
            self.min_clearance[name] = float(value)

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
        self._update_clearance()
        self._record()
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
                return Outcome(True)
            to_go = float(np.linalg.norm(point - targets[index])) + float(legs[index])
            if to_go < best - 0.05:
                best, best_time = to_go, self.time
            if self.time - best_time > stall_time:
                return Outcome(False, f"no progress toward ({goal[0]:.2f}, {goal[1]:.2f}) for {stall_time:.0f} s "
                                      f"(stopped {dist:.2f} m away)")
            if self.time - start > max_time:
                return Outcome(False, f"did not reach ({goal[0]:.2f}, {goal[1]:.2f}) within {max_time:.0f} s")
            sensed = self._sense()
            step = self.controller.step(self.pose, sensed, targets, holding, law=law)
            index = step.waypoint_index
            if step.filter_active:
                self.filter_interventions += 1
            if step.braked:
                self.filter_failures += 1
            if step.arrived:
                return Outcome(True)
            self._apply(float(step.command[0]), float(step.command[1]))

    def drive_routed(self, goal: np.ndarray, accept_within: float = 0.0) -> Outcome:
        """:meth:`drive` to ``goal``; a stall within ``accept_within`` of it counts as arrived; a stall
        farther away follows a global grid route through the known and sensed map (other objects at
        their estimated disks) and tries again (:mod:`rip_opt.sim.routing`)."""
        first = self.drive(goal)
        if first.ok:
            return first
        if np.linalg.norm(self._controlled_point() - np.asarray(goal, dtype=float)) <= accept_within:
            return Outcome(True)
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
        if route is None:
            return Outcome(False, f"{first.reason}; no route around the obstacles known so far")
        self.notes.append(f"t={self.time:.1f} s: drive stalled ({first.reason}); "
                          f"following a {len(route)}-waypoint route")
        # Along a route that is free in the map, a go-to-point input filtered by the CBF-QP is enough;
        # the filter keeps the robot safe where the field's separation assumptions break.
        second = self.drive(route, law="direct")
        return second if second.ok else Outcome(False, f"{first.reason}; the detour failed too: {second.reason}")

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
    def _planning_camera(self, obj: int) -> Camera:
        """The camera the planner assumes for ``obj``: the real one, with its range shortened below every
        distance (to the estimate) from which the object was expected but not seen (condition (i))."""
        limit = self._range_limit.get(obj)
        if limit is None or limit >= self.camera.sensing_range:
            return self.camera
        return Camera(max(limit, 1e-3), self.camera.sigma0, self.camera.kappa)

    def _planner(self, obj: int, params: object | None = None, radius: float | None = None) -> InformativeTreePlanner:
        return InformativeTreePlanner(
            self.scenario.workspace, self._planning_camera(obj),
            params if params is not None else self.scenario.planner,  # type: ignore[arg-type]
            robot_radius=self._plan_radius if radius is None else radius,
            object_radii={o.name: o.radius for o in self.scenario.objects},
            sensed_obstacles=self.memory.planning_obstacles())

    def plan_for(self, obj: int) -> InformativePlan | str:
        """Tree (then refinement) plan for object ``obj`` from the current pose and online belief.

        The planner is asked with the field's disk and the objects as obstacles; when the robot stands
        where that start is not free (an estimate moved onto it, or it was pushed close to an obstacle),
        it is asked again without the objects, then with the robot's true radius.
        """
        seed = int(self.rng.integers(2**31 - 1))
        base = self.scenario.planner
        relaxed = dataclasses.replace(base, objects_as_obstacles=False)
        attempts = ((base, self._plan_radius), (relaxed, self._plan_radius), (relaxed, self.robot.radius))
        error = ""
        for params, radius in attempts:
            try:
                plan = self._planner(obj, params, radius).plan(self.pose, self.belief, obj, seed=seed)
            except PlanningError as exc:
                error = str(exc)
                continue
            objects_as_obstacles, planned_radius = params.objects_as_obstacles, radius
            break
        else:
            return f"the informative planner cannot start here: {error}"
        tree_cost, tree_time = plan.cost, plan.time
        refine_status, refine_time = "disabled", 0.0
        if plan.succeeded and self.scenario.refine.enabled and plan.waypoints.shape[0] > 2:
            plan, refine_status, refine_time = self._refine(plan, objects_as_obstacles, planned_radius)
        self._plan_records.append(PlanRecord(
            time=self.time, object=self.names[obj], status=plan.status.value, source=plan.source,
            n_waypoints=int(plan.waypoints.shape[0]), tree_cost=float(tree_cost), final_cost=float(plan.cost),
            tree_time=float(tree_time), refine_status=refine_status, refine_time=refine_time,
            iterations=plan.iterations, nodes=plan.nodes))
        self._planned_paths.append((self.time, np.array(plan.waypoints)))
        return plan

    def _refine(self, plan: InformativePlan, objects_as_obstacles: bool,
                radius: float) -> tuple[InformativePlan, str, float]:
        t0 = time.perf_counter()
        try:
            if self.refine_cache is None:
                self.refine_cache = InfoRefineSolverCache()
            refined = refine(plan, self.scenario.workspace, self._planning_camera(plan.object_index), self.belief,
                             robot_radius=radius,
                             object_radii={o.name: o.radius for o in self.scenario.objects},
                             sensed_obstacles=self.memory.planning_obstacles(),
                             objects_as_obstacles=objects_as_obstacles,
                             params=self.scenario.refine, cache=self.refine_cache)
        except RipOptError as exc:
            self.notes.append(f"refinement failed ({exc}); the tree plan was used")
            return plan, "error", time.perf_counter() - t0
        info = refined.refinement_info or {}
        status = str(info.get("ipopt_status", info.get("status", refined.source)))
        return refined, status, time.perf_counter() - t0

    # ------------------------------------------------------------------ actions
    def _measure(self) -> set[int]:
        """Camera readings from the current pose fused into the online belief; returns who was seen."""
        readings = self.camera.measure(self.pose, self.true_positions, self.truth_sight, self.rng)
        if self.holding is not None:
            readings = tuple(m for m in readings if m.object_index != self.holding)
        self.belief = self.belief.update(readings, self.camera)
        self._snapshot_belief()
        return {m.object_index for m in readings}

    def grasp(self, obj: int) -> Outcome:
        """``GraspObject(i)``: localise (informative waypoints, replanning) then grasp if really there."""
        if self.holding is not None:
            return Outcome(False, f"the gripper already holds {self.names[self.holding]}")
        name = self.names[obj]
        eps = self.scenario.planner.epsilon
        replans = 0
        while True:
            if self.belief.marginal_det(obj) <= eps:
                break
            plan = self.plan_for(obj)
            if isinstance(plan, str):
                return Outcome(False, plan)
            if not plan.succeeded:
                return Outcome(False, f"no informative path for {name} ({plan.status.value}: {plan.stop_reason})")
            fired = None
            waypoints = plan.waypoints
            for k in range(waypoints.shape[0]):
                if k > 0:
                    outcome = self.drive_routed(waypoints[k],
                                                accept_within=3 * self.scenario.controller.arrive_tolerance)
                    if not outcome.ok:
                        fired = ("unreachable_waypoint", f"waypoint {k} unreachable: {outcome.reason}")
                        break
                seen = self._measure()
                next_point = waypoints[k + 1] if k + 1 < waypoints.shape[0] else plan.grasp_point
                decision = check_replanning(
                    k, self.belief, plan.offline_means[k + 1][obj], float(plan.dets[k + 1]),
                    None if next_point is None else np.asarray(next_point),
                    self.memory.planning_obstacles(), self.robot.radius, self.scenario.controller,
                    obj=obj)
                if obj in seen:
                    # The object was seen: the estimate is fresh, earlier blind spots no longer apply.
                    self._range_limit.pop(obj, None)
                if decision.condition == "uncertainty" and obj not in seen:
                    expected = float(np.linalg.norm(plan.offline_means[k + 1][obj] - self.pose[:2]))
                    limit = expected - self.params.range_backoff
                    self._range_limit[obj] = min(self._range_limit.get(obj, math.inf), limit)
                if decision.condition is not None:
                    detail = ", ".join(f"{key}={_fmt(value)}" for key, value in decision.detail.items())
                    fired = (decision.condition, detail)
                    break
            if fired is None and self.belief.marginal_det(obj) <= eps:
                break
            if fired is None:
                fired = ("uncertainty", f"det Σ = {self.belief.marginal_det(obj):.2e} > ε after the plan")
            event = ReplanEvent(self.time, name, fired[0], k, (float(self.pose[0]), float(self.pose[1])), fired[1])
            self.replans.append(event)
            self._replan_buffer.append(event)
            replans += 1
            if self.belief.marginal_det(obj) <= eps:
                break  # localised on the way: go and grasp it (the replanning event stays in the log)
            if replans > self.params.max_replans:
                return Outcome(False, f"{name} was not localised after {replans - 1} replans; last: ({fired[0]}) "
                                      f"{fired[1]}")
        return self._approach_and_grasp(obj)

    def _grasp_free_space(self) -> FreeSpace:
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
            target = grasp_point(mean, contact, self.pose[:2], self._grasp_free_space())
            if target is None:
                return Outcome(False, f"no collision-free grasp point around the estimate of {name}")
            reached = self.drive_routed(target, accept_within=self.params.grasp_tolerance)
            if not reached.ok and np.linalg.norm(self.pose[:2] - target) > contact + self.params.grasp_tolerance:
                return Outcome(False, f"could not reach the grasp point of {name}: {reached.reason}")
            self.turn_towards(mean)
            self._measure()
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
        self._last_grasp_stats = (det, inside)
        if det > self.scenario.planner.epsilon:
            return Outcome(False, f"{name} is not localised (det Σ = {det:.2e} > ε)")
        if miss > self.params.grasp_tolerance:
            return Outcome(False, f"{name} is not within reach at the grasp point: its true centre is {miss:.2f} m "
                                  f"from the gripper (tolerance {self.params.grasp_tolerance:.2f} m)")
        self.holding = obj
        self.true_positions[obj] = gripper
        self.belief = self.belief.with_known_position(obj, gripper, self.params.released_floor)
        self._snapshot_belief()
        return Outcome(True)

    def put_down(self) -> None:
        obj = self.holding
        assert obj is not None
        self.holding = None
        self.belief = self.belief.with_known_position(obj, self.true_positions[obj], self.params.released_floor)
        self._snapshot_belief()
        # Back off so the released object is not in contact with the robot.
        for _ in range(int(self.params.backoff_distance / (0.5 * self.robot.v_max * self.params.dt)) + 1):
            self._apply(-0.5 * self.robot.v_max, 0.0)

    def _blocker(self, obj: int, goal: np.ndarray) -> int | None:
        """Another object whose estimated disk occupies the release spot of ``obj``."""
        reach = self.robot.radius + float(self.radii[obj])
        for j in range(len(self.names)):
            if j == obj:
                continue
            if np.linalg.norm(self.belief.mean[j] - goal) < reach + self.radii[j] + 0.05:
                return j
        return None

    def _nearest_object(self, obj: int, within: float) -> int | None:
        best, best_d = None, within
        for j in range(len(self.names)):
            if j == obj:
                continue
            d = float(np.linalg.norm(self.belief.mean[j] - self.pose[:2])) - self.radii[j]
            if d < best_d:
                best, best_d = j, d
        return best

    def release(self, obj: int, region: str) -> Outcome:
        """``ReleaseObject(i, ℓ)``: carry the combined disk to the region, Fix mode if blocked."""
        if self.holding != obj:
            return Outcome(False, f"{self.names[obj]} is not held")
        goal = self.scenario.workspace.region(region).centroid
        fixes = 0
        while True:
            blocker = self._blocker(obj, goal)
            if blocker is None:
                outcome = self.drive_routed(goal)
                if outcome.ok:
                    break
                blocker = self._nearest_object(obj, within=self.params.blocker_distance)
                if blocker is None:
                    return Outcome(False, f"release of {self.names[obj]} in {region} failed: {outcome.reason}")
                reason = f"{self.names[blocker]} stops the progress ({outcome.reason})"
            else:
                reason = f"{self.names[blocker]} occupies the release spot in {region}"
            fixes += 1
            if fixes > self.params.max_fixes:
                return Outcome(False, f"Fix mode could not clear the way for {self.names[obj]} to {region}")
            fixed = self.fix_mode(obj, blocker, goal, reason)
            if not fixed.ok:
                return Outcome(False, f"Fix mode failed: {fixed.reason}")
        self.put_down()
        return Outcome(True)

    def _spot(self, disk_radius: float, path_start: np.ndarray, path_goal: np.ndarray,
              exclude: int) -> np.ndarray | None:
        others = [j for j in range(len(self.names)) if j != exclude and j != self.holding]
        keep = [r.centroid for r in self.scenario.workspace.regions]
        return choose_out_of_way_spot(
            self._grasp_free_space(), self.pose[:2], path_start, path_goal,
            [self.belief.mean[j] for j in others], [float(self.radii[j]) for j in others], keep, disk_radius,
            self.rng)

    def fix_mode(self, obj: int, blocker: int, goal: np.ndarray, reason: str) -> Outcome:
        """``DisassembleObject``: put ``obj`` down off the path, move ``blocker`` away, grasp ``obj`` again."""
        atom = f"release({self.names[obj]}, ...)"
        carried = self.robot.radius + float(self.radii[obj])
        drop = self._spot(carried, self.pose[:2], goal, exclude=obj)
        if drop is None:
            return Outcome(False, "no free spot to put the held object down")
        ok = self._fix_action(obj, drop, atom, reason)
        if not ok.ok:
            return ok
        grasped = self._run_fix_grasp(blocker)
        if not grasped.ok:
            return self._recover(obj, grasped)
        away = self._spot(self.robot.radius + float(self.radii[blocker]), self.true_positions[obj], goal,
                          exclude=blocker)
        if away is None:
            return Outcome(False, f"no free spot to move {self.names[blocker]} to")
        moved = self._fix_action(blocker, away, atom, reason)
        if not moved.ok:
            if self.holding is not None:
                self.put_down()
            return self._recover(obj, moved)
        return self._run_fix_grasp(obj)

    def _recover(self, obj: int, failure: Outcome) -> Outcome:
        """After a failed Fix step, grasp the originally held object again so the gripper state matches
        what the symbolic controller believes; a failure to do so ends the mission."""
        if self.holding is not None and self.holding != obj:
            self.put_down()
        if self.holding != obj:
            again = self._run_fix_grasp(obj)
            if not again.ok:
                raise MissionAborted(f"Fix mode failed ({failure.reason}) and {self.names[obj]} could not be "
                                     f"grasped again: {again.reason}")
        return failure

    def _fix_action(self, obj: int, destination: np.ndarray, blocked: str, reason: str) -> Outcome:
        """``DisassembleObject(obj, destination)``: carry the held ``obj`` there and put it down."""
        start_time = self.time
        start = self.true_positions[obj].copy()
        index = self._begin_action()
        outcome = self.drive_routed(destination)
        if outcome.ok:
            self.put_down()
        self._end_action(index, ActionRecord(index, f"disassemble({self.names[obj]}, x**)", "disassemble",
                                             self.names[obj], None, start_time, self.time, outcome.ok,
                                             outcome.reason, fix=True))
        if outcome.ok:
            self.fixes.append(FixEvent(start_time, blocked, self.names[obj], (float(start[0]), float(start[1])),
                                       (float(self.true_positions[obj][0]), float(self.true_positions[obj][1])),
                                       reason))
        return outcome

    def _run_fix_grasp(self, obj: int) -> Outcome:
        start_time = self.time
        index = self._begin_action()
        plans_before = len(self._plan_records)
        replans_before = len(self._replan_buffer)
        outcome = self.grasp(obj)
        self._end_action(index, self._grasp_record(index, f"grasp({self.names[obj]})", obj, start_time, outcome,
                                                   plans_before, replans_before, fix=True))
        return outcome

    def _grasp_record(self, index: int, atom: str, obj: int, start_time: float, outcome: Outcome,
                      plans_before: int, replans_before: int, fix: bool) -> ActionRecord:
        stats = self._last_grasp_stats
        self._last_grasp_stats = (None, None)
        return ActionRecord(index, atom, "grasp", self.names[obj], None, start_time, self.time, outcome.ok,
                            outcome.reason, fix=fix, replans=tuple(self._replan_buffer[replans_before:]),
                            plans=tuple(self._plan_records[plans_before:]),
                            det_at_grasp=stats[0], truth_in_3sigma=stats[1])

    # ------------------------------------------------------------------ the mission
    def run(self) -> MissionResult:
        wall0 = time.perf_counter()
        status, reason = "running", ""
        failures: list[str] = []
        try:
            symbolic = SymbolicController(self.scenario.task, self.names, self.scenario.region_names)
        except TaskInfeasible as exc:
            return self._result(False, "infeasible", f"the task cannot be done: {exc}", wall0)
        except RipOptError as exc:
            return self._result(False, "invalid_task", f"the task cannot be used: {exc}", wall0)
        try:
            while True:
                if symbolic.is_satisfied(self.params.n_cycles):
                    status, reason = "success", "the task is satisfied"
                    break
                action = symbolic.next_action()
                if action is None:
                    status, reason = "success", "the task is satisfied"
                    break
                outcome = self._execute(action)
                if outcome.ok:
                    symbolic.report_success(action)
                else:
                    logger.info("action %s failed: %s", action.atom, outcome.reason)
                    failures.append(f"{action.atom} at t={self.time:.1f} s: {outcome.reason}")
                    symbolic.report_failure(action)
        except TaskInfeasible as exc:
            status, reason = "infeasible", f"the task cannot be done: {exc}" + (
                f" (failed: {'; '.join(failures)})" if failures else "")
        except MissionTimeout as exc:
            status, reason = "timeout", str(exc)
        except MissionAborted as exc:
            status, reason = "aborted", str(exc)
        except RipOptError as exc:
            status, reason = "error", f"{type(exc).__name__}: {exc}"
        return self._result(status == "success", status, reason, wall0)

    def _execute(self, action: object) -> Outcome:
        kind = action.kind  # type: ignore[attr-defined]
        obj = self.names.index(action.obj)  # type: ignore[attr-defined]
        index = self._begin_action()
        start_time = self.time
        plans_before = len(self._plan_records)
        replans_before = len(self._replan_buffer)
        if kind == "grasp":
            outcome = self.grasp(obj)
            self._end_action(index, self._grasp_record(index, action.atom, obj, start_time, outcome,  # type: ignore[attr-defined]
                                                       plans_before, replans_before, fix=False))
        else:
            region = action.region  # type: ignore[attr-defined]
            outcome = self.release(obj, region)
            self._end_action(index, ActionRecord(index, action.atom, "release", self.names[obj], region,  # type: ignore[attr-defined]
                                                 start_time, self.time, outcome.ok, outcome.reason))
        return outcome

    def _result(self, success: bool, status: str, reason: str, wall0: float) -> MissionResult:
        trace = Trace(
            times=np.array(self._trace_t), poses=np.array(self._trace_pose), action_index=np.array(self._trace_action),
            holding=np.array(self._trace_hold), object_positions=np.array(self._trace_obj), object_names=self.names,
            belief_times=np.array(self._belief_t), belief_means=np.array(self._belief_mean),
            belief_covariances=np.array(self._belief_cov), sensed_obstacles=sensed_shapes(self.memory),
            planned_paths=tuple(self._planned_paths))
        return MissionResult(
            scenario=self.scenario.name, seed=self.seed, success=success, status=status, reason=reason,
            actions=tuple(a for a in self.actions if a is not None), replans=tuple(self.replans),
            fixes=tuple(self.fixes),
            min_clearance=dict(self.min_clearance), path_length=self.path_length, sim_time=self.time,
            wall_time=time.perf_counter() - wall0, trace=trace, filter_interventions=self.filter_interventions,
            filter_failures=self.filter_failures, notes=tuple(self.notes))
