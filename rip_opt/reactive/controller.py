"""ReactiveController: diffeomorphic sensor-based field plus the CBF-QP safety filter
(docs/concepts/reactive-control.md#safety-filter).

One :meth:`ReactiveController.step`:

1. the controlled point is the robot centre, or, while holding an object of radius ρ, the centre of
   the disk of radius ``ρ + r`` holding both (:mod:`rip_opt.reactive.gripping`); the field treats it
   as a body of that radius (the paper's model), or of ``max(r, ρ)`` with ``carry_barriers``;
2. h is taken from the cache (rebuilt only when the mapped polygons or the body radius change) and
   evaluated at the controlled point and at the target;
3. the local free space LF is built in the model space from the model disks, the free workspace
   edges, the sensed convex obstacles and the movable disks (all dilated by the body radius);
4. nominal input: the unicycle law pulled back through h (free robot) or the fully actuated law for
   the gripped disk mapped through ``T(ψ)⁻¹`` (holding);
5. the CBF-QP filter keeps the look-ahead disk clear of every sensed obstacle, movable object and
   the workspace boundary (signed distances, the ``n_slots`` most critical barriers) — while holding,
   the circumscribed disk, or with ``carry_barriers`` the robot's own disk and, through a second
   look-ahead point at the object's centre, the object's own disk (see below); its answer is
   checked before it is applied (finite, input bounds, barrier residuals, objective no worse than
   braking's: by the filter itself for this package's filters, which mark the result
   ``command_checked``, else here); if the solver fails or its answer fails the check the robot brakes
   (``v = ω = 0``) and the step says so (``filter_status`` ``"solver_failed"`` or ``"rejected"``).

Carrying with ``carry_barriers`` (beyond the paper, docs/concepts/reactive-control.md#gripping).  The object's centre
``p_o = x + (r + ρ) e(ψ)`` moves with ``ṗ_o = J(ψ, r + ρ) (v, ω)``, so its barriers
``h_o,j = sd_j(p_o) − (ρ + margin)`` enter the same QP as rows ``∇h_o,jᵀ J(ψ, r + ρ) u ≥ −α h_o,j``
beside the robot's rows at ``p_r = x + d e(ψ)`` with radius ``r + max(margin, d)``.  Guarantee: while
the filter's slack is zero, ``{h ≥ 0}`` of every row is forward invariant in continuous time, so the
robot disk and the object disk each stay clear (by ``margin``) of every obstacle the robot senses and
of the workspace boundary, whatever gap they pass through; the pair is no longer inflated to the
circumscribed disk, so it passes any gap wider than ``2 max(r, ρ) + 2 margin`` that it can enter
straight.  Not guaranteed: progress (the field steers the disk of radius ``max(r, ρ)`` about the
controlled point and does not align the heading before a narrow passage, so a badly aligned pair may
be held at the gap by the filter, which the runner treats as a stall), obstacles not yet sensed, and
the discretisation error of a finite control period.
"""

from __future__ import annotations

import logging
import math
import operator
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, SupportsFloat, cast

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError, ParameterError
from rip_opt.formulations import qp_solvers
from rip_opt.formulations.cbf_qp import (
    BRAKE_STATUSES,
    CbfQpClarabel,
    CbfQpError,
    CbfQpFastPath,
    CbfQpFilter,
    CbfQpResult,
    CbfQpSpec,
    FilterStatus,
    barrier_rows,
    command_violation,
)
from rip_opt.params.controller import ControllerParams
from rip_opt.reactive.convex import inward_normals, row_norms, vector_norm
from rip_opt.reactive.diffeomorphism import Diffeomorphism, DiffeomorphismCache
from rip_opt.reactive.distance import EdgeSet, exterior_vertices
from rip_opt.reactive.gripping import gripped_disk, gripping_inputs
from rip_opt.reactive.kernels import KERNELS
from rip_opt.reactive.laws import (
    fully_actuated_model_input,
    pull_back_fully_actuated,
    pull_back_unicycle,
    pull_back_unicycle_heading,
    saturate_jointly,
    unicycle_model_command,
)
from rip_opt.reactive.local_freespace import local_free_space
from rip_opt.reactive.sensed import SensedWorld

logger = logging.getLogger(__name__)

_NO_VALUES = np.empty(0)
_NO_POINTS = np.empty((0, 2))
for _empty in (_NO_VALUES, _NO_POINTS):
    _empty.setflags(write=False)


class SafetyFilter(Protocol):
    """Anything with the CBF-QP filter's ``solve`` (``offsets``, per-row look-ahead distances, is passed
    only with ``carry_barriers``)."""

    def solve(self, u_nom: Any, psi: Any, h: Any, grad_h: Any, offsets: Any = None) -> CbfQpResult: ...


FilterFactory = Callable[[CbfQpSpec], SafetyFilter]
_OWN_FILTERS: tuple[type, ...] = (CbfQpFastPath, CbfQpClarabel, CbfQpFilter)


@dataclass(frozen=True)
class ControlStep:
    """Outcome of one control step.

    ``command`` = the ``(v, ω)`` to apply; ``nominal`` = the field's input; ``filtered`` = the
    filter's output (equal to ``nominal`` when the filter is off); ``filter_active``,
    ``filter_status`` (a :class:`~rip_opt.formulations.cbf_qp.FilterStatus`; ``"off"`` when disabled,
    ``"solver_failed"`` or ``"rejected"`` when the robot braked); ``barrier_values`` of the slots passed to the filter;
    ``model_position`` ``h(x)``; ``target`` the point tracked now, ``waypoint_index`` its index,
    ``arrived`` whether the last target is reached; ``local_free_space`` the LF polygon (model space);
    ``field_time``/``filter_time`` in seconds.
    """

    command: np.ndarray
    nominal: np.ndarray
    filtered: np.ndarray
    filter_active: bool
    filter_status: FilterStatus
    barrier_values: np.ndarray
    model_position: np.ndarray
    target: np.ndarray
    waypoint_index: int
    arrived: bool
    local_free_space: np.ndarray
    field_time: float
    filter_time: float

    @property
    def braked(self) -> bool:
        """True when the filter gave no usable command (failed or rejected) and the robot was stopped."""
        return self.filter_status in BRAKE_STATUSES


_new_object = object.__new__


def _control_step(**fields: Any) -> ControlStep:
    """A :class:`ControlStep` with its fields set at once (the frozen dataclass's ``__init__`` sets each of
    its thirteen fields through ``object.__setattr__``, about 2 µs per step); the same frozen object."""
    step: ControlStep = _new_object(ControlStep)
    step.__dict__.update(fields)
    return step


def _default_factory(solver: str) -> FilterFactory:
    """The filter the solver name selects (:func:`rip_opt.formulations.qp_solvers.make_filter`: ``"DAQP"``
    the fast path, ``"CLARABEL"`` Clarabel called directly, ``"CVXPY:<solver>"`` or another cvxpy
    solver's name the cvxpy reference formulation)."""
    qp_solvers.check_solver_name(solver)
    return lambda spec: qp_solvers.make_filter(spec, solver)


def condition_at_most(jacobian: np.ndarray, limit: float) -> bool:
    """Whether the 2 × 2 matrix's condition number ``σ₁/σ₂`` is at most ``limit ≥ 1`` (``σ₁ ≤ limit σ₂``).

    Without an SVD: ``σ₁² + σ₂² = ‖M‖²_F = S`` and ``σ₁σ₂ = |det M| = D``, so ``κ + 1/κ = S / D`` with
    ``κ = σ₁/σ₂ ≥ 1``; ``κ + 1/κ`` increases with ``κ``, hence ``κ ≤ L ⇔ S ≤ (L + 1/L) D``.  A singular
    matrix passes only when it is zero (``0 ≤ L · 0``, as for the singular values themselves).
    """
    (a, b), (c, d) = jacobian.tolist()
    frobenius2 = a * a + b * b + c * c + d * d
    return frobenius2 <= (limit + 1.0 / limit) * abs(a * d - b * c)


class RobotLimits(Protocol):
    """What the controller needs of a robot (:class:`~rip_opt.world.scenario.RobotSpec` has it)."""

    @property
    def radius(self) -> float: ...
    @property
    def v_max(self) -> float: ...
    @property
    def omega_max(self) -> float: ...
    @property
    def sensing_range(self) -> float: ...


def _held_radius(holding: object) -> float | None:
    if holding is None or holding is False:
        return None
    value = getattr(holding, "radius", holding)
    try:
        rho = float(cast("SupportsFloat", value))
    except (TypeError, ValueError) as exc:
        raise GeometryError(
            f"holding must be None, an object radius or an object with .radius, got {holding!r}"
        ) from exc
    if not (math.isfinite(rho) and rho > 0):
        raise GeometryError(f"held object radius must be positive, got {rho}")
    return rho


class ReactiveController:
    """Tracks a target or a list of waypoints among mapped and unmapped obstacles
    (docs/concepts/reactive-control.md#reactive-control).

    Parameters
    ----------
    workspace : Workspace or shapely Polygon
        The workspace (its boundary polygon is used).
    robot_radius : float
        The robot's radius ``r`` (m).
    v_max, omega_max : float
        Input bounds (m/s, rad/s).
    sensing_range : float
        Radius of the sensing disk that bounds the local free space (m).
    params : ControllerParams, optional
        Field, filter and replanning parameters (defaults when omitted).
    filter_factory : callable, optional
        Builds the safety filter from its specification (default: from ``params.qp_solver``).

    Raises
    ------
    ParameterError
        For non-positive or non-finite sizes and limits.
    GeometryError
        For a workspace that is not a valid polygon.
    """

    def __init__(
        self,
        workspace: object,
        robot_radius: float,
        v_max: float,
        omega_max: float,
        sensing_range: float,
        params: ControllerParams | None = None,
        filter_factory: FilterFactory | None = None,
    ) -> None:
        for name, value in (("robot_radius", robot_radius), ("v_max", v_max), ("omega_max", omega_max),
                            ("sensing_range", sensing_range)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
        ws = getattr(workspace, "boundary_geometry", workspace)
        if not isinstance(ws, BaseGeometry) or ws.geom_type != "Polygon" or not ws.is_valid:
            raise GeometryError("workspace must be a valid shapely Polygon or have .boundary_geometry")
        self.workspace: Polygon = ws
        self.robot_radius = float(robot_radius)
        self.v_max = float(v_max)
        self.omega_max = float(omega_max)
        self.sensing_range = float(sensing_range)
        self.params = params or ControllerParams()
        self._factory = filter_factory or _default_factory(self.params.qp_solver)
        self._filters: dict[float, SafetyFilter] = {}
        self._specs: dict[float, CbfQpSpec] = {}
        self._own_check: dict[float, bool] = {}
        self.cache = DiffeomorphismCache()
        self._ids: dict[tuple[str, tuple[int, ...]], tuple[tuple[object, ...], object]] = {}
        self._last_tuple: dict[str, tuple[tuple[object, ...], object]] = {}  # per tag: the last key tuple, its value
        self._goal: tuple[Diffeomorphism, bytes, np.ndarray] | None = None
        self._last_diffeo: Diffeomorphism | None = None
        self._boundary_vertices = exterior_vertices(ws)
        self._route: bytes | None = None
        self._index = 0

    @classmethod
    def from_robot(cls, workspace: object, robot: RobotLimits, params: ControllerParams | None = None,
                   filter_factory: FilterFactory | None = None) -> ReactiveController:
        """Build from a scenario's ``RobotSpec`` (radius, v_max, omega_max, sensing_range)."""
        return cls(workspace, robot.radius, robot.v_max, robot.omega_max,
                   robot.sensing_range, params, filter_factory)

    # ------------------------------------------------------------------------------------ caches
    def _memo_hit(self, key_objs: tuple[object, ...], tag: str) -> Any:
        """The value kept for the identity of ``key_objs``' elements and ``tag``, or None.  The same tuple
        object as the last one seen with ``tag`` holds the same elements: its value without the lookup."""
        last = self._last_tuple.get(tag)
        if last is not None and last[0] is key_objs:
            return last[1]
        hit = self._ids.get((tag, tuple(map(id, key_objs))))
        if hit is not None and all(map(operator.is_, hit[0], key_objs)):
            self._last_tuple[tag] = (key_objs, hit[1])
            return hit[1]
        return None

    def _memo_keep(self, key_objs: tuple[object, ...], tag: str, value: Any) -> None:
        if len(self._ids) > 16:
            self._ids.clear()
            self._last_tuple.clear()
        self._ids[(tag, tuple(map(id, key_objs)))] = (key_objs, value)
        self._last_tuple[tag] = (key_objs, value)

    def _memo(self, key_objs: tuple[object, ...], tag: str, build: Callable[[], Any]) -> Any:
        """``build()`` once per identity of ``key_objs`` (the sensed map's objects) and ``tag``."""
        value = self._memo_hit(key_objs, tag)
        if value is None:
            value = build()
            self._memo_keep(key_objs, tag, value)
        return value

    def diffeomorphism(self, sensed: SensedWorld, body_radius: float,
                       field_map: tuple[BaseGeometry, ...] | None = None) -> Diffeomorphism:
        """h for the mapped polygons of ``sensed`` (or the polygons ``field_map``) and a body of ``body_radius``."""
        polygons = sensed.mapped_polygons if field_map is None else field_map
        diffeo: Diffeomorphism = self._memo(
            polygons, f"diffeo:{body_radius!r}",
            lambda: self.cache.get(self.workspace, polygons, body_radius, self.params.diffeo),
        )
        if self._last_diffeo is not diffeo:  # the cache updates from the map used last
            if not self.cache.touch(diffeo):  # kept here but no longer stored there: stored again
                diffeo = self.cache.get(self.workspace, polygons, body_radius, self.params.diffeo)
                self._memo_keep(polygons, f"diffeo:{body_radius!r}", diffeo)
            self._last_diffeo = diffeo
        return diffeo

    def field_radius(self, holding: object = None) -> float:
        """The radius of the body the field steers: the robot's, or while holding the gripped disk's
        (``max(r, ρ)`` with ``carry_barriers``), plus ``field_margin`` (module docstring, step 1)."""
        rho = _held_radius(holding)
        if rho is None:
            body = self.robot_radius
        else:
            body = rho + self.robot_radius  # as gripped_disk adds them: the same float, the same cached map
            if self.params.carry_barriers:
                body = max(self.robot_radius, rho)
        return body + self.params.field_margin

    def map_work(self, sensed: SensedWorld, holding: object = None,
                 field_map: tuple[BaseGeometry, ...] | None = None) -> int:
        """The map work the next field step with ``sensed`` (its field on ``field_map`` if given) and
        ``holding`` would do, in mapped polygons (re)built (:meth:`DiffeomorphismCache.work`): 0 when its
        map is ready."""
        body = self.field_radius(holding)
        key_objs = sensed.mapped_polygons if field_map is None else field_map
        kept = self._memo_hit(key_objs, f"diffeo:{body!r}")
        if kept is not None and (kept is self._last_diffeo or self.cache.stores(kept)):
            return 0
        return self.cache.work(self.workspace, key_objs, body, self.params.diffeo)

    def _model_goal(self, diffeo: Diffeomorphism, target: np.ndarray) -> np.ndarray:
        """``h(target)``, kept while the map and the target stay the same."""
        key = target.tobytes()
        if self._goal is None or self._goal[0] is not diffeo or self._goal[1] != key:
            self._goal = (diffeo, key, diffeo.evaluate(target).h)
        return self._goal[2]

    def safety_filter(self, lookahead: float) -> SafetyFilter:
        """The filter for a look-ahead distance (built once per distance)."""
        f = self._filters.get(lookahead)
        if f is None:
            spec = CbfQpSpec(
                n_slots=self.params.n_slots, v_max=self.v_max, omega_max=self.omega_max,
                lookahead=lookahead, alpha=self.params.alpha, slack_penalty=self.params.slack_penalty,
            )
            f = self._factory(spec)
            self._filters[lookahead] = f
            self._specs[lookahead] = spec
            # This module's own filters, built on this very spec, check their answers themselves with
            # command_violation's check on the same rows (CbfQpResult.command_checked).
            self._own_check[lookahead] = type(f) in _OWN_FILTERS and getattr(f, "spec", None) is spec
        return f

    # ---------------------------------------------------------------------------------- targets
    def _current_target(self, controlled: np.ndarray, targets: np.ndarray,
                        key: bytes) -> tuple[np.ndarray, int, bool]:
        """The waypoint to steer to, its index and whether the last one is reached; ``key``: the route's
        bytes (a new route starts again from its first waypoint)."""
        if key != self._route:
            self._route = key
            self._index = 0
        tol = self.params.arrive_tolerance
        while self._index < len(targets) - 1 and vector_norm(controlled - targets[self._index]) <= tol:
            self._index += 1
        target = targets[self._index]
        done = self._index == len(targets) - 1 and vector_norm(controlled - target) <= tol
        return target, self._index, done

    def arrived(self, pose: object, target: object, holding: object = None) -> bool:
        """Whether the controlled point (robot centre or gripped-disk centre) is within
        ``arrive_tolerance`` of ``target``."""
        q = np.asarray(pose, dtype=float)
        rho = _held_radius(holding)
        point = q[:2] if rho is None else gripped_disk(q, self.robot_radius, rho)[0]
        return bool(np.linalg.norm(point - np.asarray(target, dtype=float)) <= self.params.arrive_tolerance)

    # ------------------------------------------------------------------------------------- step
    def _model_obstacle_points(self, diffeo: Diffeomorphism, sensed: SensedWorld, y: np.ndarray,
                               body: float, convex_query: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
        """Nearest points of every free-space obstacle to the model position ``y``; ``convex_query``: the
        convex obstacles' signed distances and gradients at ``y`` (the tail of the barrier query of
        :meth:`step`), None when there are none."""
        centers, radii, ws, wn = self._memo((diffeo,), "model_geometry",
                                            lambda: tuple(np.ascontiguousarray(a, dtype=float) for a in (
                                                *diffeo.model_disks, diffeo.free_workspace,
                                                inward_normals(diffeo.free_workspace))))
        if KERNELS is not None:  # the same floats by the compiled loop (rip_opt.reactive.kernels)
            sd, grad = convex_query if convex_query is not None else (_NO_VALUES, _NO_POINTS)
            movable_centers = np.ascontiguousarray(sensed.movable_centers, dtype=float)
            movable_radii = np.ascontiguousarray(sensed.movable_radii, dtype=float)
            out = np.empty((len(radii) + len(ws) + len(sd) + len(movable_radii), 2))
            KERNELS.model_obstacle_points(float(y[0]), float(y[1]), centers, radii, ws, wn, np.ascontiguousarray(sd),
                                          np.ascontiguousarray(grad), float(body), movable_centers, movable_radii,
                                          out)
            return out
        pts = []
        if len(radii):
            gap = y - centers
            dist = row_norms(gap)
            pts.append(centers + radii[:, None] * gap / np.where(dist > 0, dist, 1.0)[:, None])
        d = y - ws
        s = d[:, 0] * wn[:, 0] + d[:, 1] * wn[:, 1]  # einsum("ij,ij->i")'s floats without its argument parsing
        pts.append(y - s[:, None] * wn)
        if convex_query is not None:
            sd, grad = convex_query
            near = y - sd[:, None] * grad + body * grad
            pts.append(near)
        if len(sensed.movable_radii):
            gap = y - sensed.movable_centers
            dist = row_norms(gap)
            unit = gap / np.where(dist > 0, dist, 1.0)[:, None]
            pts.append(sensed.movable_centers + (sensed.movable_radii + body)[:, None] * unit)
        return np.concatenate(pts)

    def _barrier_edges(self, sensed: SensedWorld) -> EdgeSet:
        """The workspace boundary (first polygon; its barrier is −sd), the mapped polygons, then the
        convex obstacles, stacked for one query."""
        geoms = (*sensed.mapped_polygons, *sensed.convex_obstacles)
        edges: EdgeSet = self._memo(geoms, "barriers", lambda: EdgeSet.from_vertices(
            [self._boundary_vertices, *(exterior_vertices(g) for g in geoms)]))
        return edges

    def barriers(self, point: np.ndarray, sensed: SensedWorld, radius: float,
                 query: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``h_j = sd_j(point) − radius`` and ``∇h_j`` for every sensed obstacle, movable disk and the
        workspace boundary; ``query``: the signed distances and gradients of :meth:`_barrier_edges` at
        ``point`` when the caller has them (arrays this call may change)."""
        sd, grad = self._barrier_edges(sensed).distance_and_gradient(point) if query is None else query
        if KERNELS is not None:  # the same floats by the compiled loop (rip_opt.reactive.kernels)
            rows = len(sd) + len(sensed.movable_radii)
            h, grad_h = np.empty(rows), np.empty((rows, 2))
            share = sensed.movable_share
            KERNELS.barrier_rows(np.ascontiguousarray(sd), np.ascontiguousarray(grad), float(radius), float(point[0]),
                                 float(point[1]), np.ascontiguousarray(sensed.movable_centers, dtype=float),
                                 np.ascontiguousarray(sensed.movable_radii, dtype=float),
                                 None if share is None else np.ascontiguousarray(share, dtype=float), h, grad_h)
            return h, grad_h
        sd[0], grad[0] = -sd[0], -grad[0]
        if not len(sensed.movable_radii):
            return sd - radius, grad  # both fresh arrays of this query
        gap = point - sensed.movable_centers
        dist = row_norms(gap)
        disks = dist - sensed.movable_radii - radius
        if sensed.movable_share is not None:  # a teammate's disk: this robot takes its share of the pair's barrier
            disks = disks * sensed.movable_share
        return (np.concatenate([sd - radius, disks]),
                np.vstack([grad, gap / np.where(dist > 0, dist, 1.0)[:, None]]))

    def _direct_nominal(self, controlled: np.ndarray, psi: float, target: np.ndarray, rho: float | None,
                        v_lim: float, w_lim: float) -> np.ndarray:
        """Go-to-point nominal input without the diffeomorphism (the safety filter still applies).

        Robot: ``v = k_v ‖d‖ max(cos α, 0)``, ``ω = k_ω α`` with ``d = t − x`` and ``α`` the heading error;
        holding: ``(v, ω) = T_{i,c}(ψ)⁻¹ k_v (t − x_c)``; both saturated jointly.
        """
        d = target - controlled
        if rho is None:
            alpha = math.atan2(d[1], d[0]) - psi
            alpha = math.atan2(math.sin(alpha), math.cos(alpha))
            v = self.params.k_linear * vector_norm(d) * max(math.cos(alpha), 0.0)
            omega = self.params.k_angular * alpha
        else:
            v, omega = (float(c) for c in gripping_inputs(self.params.k_linear * d, psi, rho))
        return np.array(saturate_jointly(v, omega, v_lim, w_lim))

    def _filtered(self, lookahead: float, nominal: np.ndarray, psi: float, h: np.ndarray,
                  grad: np.ndarray, offsets: np.ndarray | None = None) -> tuple[np.ndarray, FilterStatus, bool]:
        """The safety filter's command, checked before it is applied.

        Whatever the filter (the default fast path, a cvxpy solver, a user's factory), its answer is
        applied only if it passes :func:`~rip_opt.formulations.cbf_qp.command_violation` against the
        barriers of this step (finite, within the input bounds, barrier rows met up to the slack, an
        objective no worse than braking's); otherwise the robot brakes (``v = ω = 0``) and the status
        is ``rejected`` (or ``solver_failed`` when the filter raised on its input).  The check runs
        here unless the filter is one of this package's own, built by the controller on this step's
        spec, and its result says it ran that same check on these rows (``command_checked``): then it
        is not run twice.
        """
        filt = self.safety_filter(lookahead)
        try:
            if offsets is None:
                result = filt.solve(nominal, psi, h, grad)
            else:
                result = filt.solve(nominal, psi, h, grad, offsets)
        except CbfQpError as exc:  # malformed barrier data: brake rather than move unfiltered
            logger.warning("safety filter rejected its input (%s); braking", exc)
            return np.zeros(2), FilterStatus.SOLVER_FAILED, True
        try:
            status = FilterStatus(result.status)
        except ValueError:
            status = FilterStatus.REJECTED
        if status not in (FilterStatus.OPTIMAL, FilterStatus.OPTIMAL_INACCURATE):
            return np.zeros(2), status if status in BRAKE_STATUSES else FilterStatus.REJECTED, True
        if self._own_check[lookahead] and result.command_checked is True:
            return np.array(result.u, dtype=float), status, bool(result.active)
        spec = self._specs[lookahead]
        A = barrier_rows(grad, psi, lookahead, offsets)
        u = np.asarray(result.u, dtype=float).reshape(-1)
        try:
            slack = float(result.slack)
        except (TypeError, ValueError):
            slack = math.nan
        violation = command_violation(spec, A, -spec.alpha * h, nominal, u, slack)
        if violation:
            logger.warning("safety filter answer (%s, solver %s) rejected: %s; braking", status.value,
                           getattr(result, "solver", "?"), violation)
            return np.zeros(2), FilterStatus.REJECTED, True
        return u.copy(), status, bool(result.active)

    def step(self, pose: object, sensed: SensedWorld, target_or_waypoints: object,
             holding: object = None, law: str = "field",
             field_map: tuple[BaseGeometry, ...] | None = None) -> ControlStep:
        """One control step from ``pose = (x, y, ψ)`` (see the module docstring).

        ``field_map``: the mapped polygons the field's diffeomorphism is built on, when it lags the
        sensed map (:mod:`rip_opt.reactive.map_staging`); the safety filter's barriers always come from
        every polygon of ``sensed``.

        ``law = "field"`` is the diffeomorphism-based field of docs/concepts/reactive-control.md#diffeomorphism; ``law =
        "direct"`` a plain
        go-to-point input (:meth:`_direct_nominal`) for following a route that is free in the map, where
        the CBF-QP filter alone keeps the robot safe.
        """
        if law not in ("field", "direct"):
            raise ParameterError(f"law must be 'field' or 'direct', got {law!r}")
        t0 = time.perf_counter()
        q = np.asarray(pose, dtype=float).reshape(-1)
        if q.shape != (3,) or not all(map(math.isfinite, q.tolist())):
            raise GeometryError(f"pose must be a finite (x, y, psi), got {pose!r}")
        if not isinstance(sensed, SensedWorld):
            raise GeometryError("sensed must be a SensedWorld")
        targets = np.asarray(target_or_waypoints, dtype=float)
        targets = targets.reshape(1, 2) if targets.shape == (2,) else targets
        route = targets.tobytes()  # the same bytes as the route of the last step: the same, checked values
        if targets.ndim != 2 or targets.shape[1] != 2 or len(targets) == 0 or (
                route != self._route and not np.isfinite(targets).all()):
            raise GeometryError("target_or_waypoints must be a finite point (2,) or waypoints (n, 2)")
        psi = float(q[2])
        rho = _held_radius(holding)
        controlled = q[:2].copy() if rho is None else gripped_disk(q, self.robot_radius, rho)[0]
        body = self.field_radius(rho)  # with carry_barriers the field keeps only the pair's half-width clear
        v_lim = self.params.nominal_saturation * self.v_max
        w_lim = self.params.nominal_saturation * self.omega_max
        target, index, done = self._current_target(controlled, targets, route)
        ahead = np.array([math.cos(psi), math.sin(psi)])
        if rho is None or self.params.carry_barriers:
            lookahead = self.params.lookahead
            radius = self.robot_radius + max(self.params.margin, lookahead)
        else:
            lookahead = rho
            radius = self.robot_radius + rho + self.params.margin
        point = q[:2] + lookahead * ahead
        barrier_query: tuple[np.ndarray, np.ndarray] | None = None
        if law == "direct":
            y, lf = controlled, np.zeros((0, 2))
            nominal = np.zeros(2) if done else self._direct_nominal(controlled, psi, target, rho, v_lim, w_lim)
        else:
            diffeo = self.diffeomorphism(sensed, body, field_map)
            jet = diffeo.evaluate(controlled)
            y = jet.h
            y_goal = self._model_goal(diffeo, target)
            convex_query = None
            if sensed.convex_obstacles:  # the barriers at the look-ahead point and the convex obstacles at y: one pass
                sd2, grad2 = self._barrier_edges(sensed).distances_and_gradients(np.array([point, y]))
                barrier_query = (sd2[0], grad2[0])
                n_convex = len(sensed.convex_obstacles)
                convex_query = (sd2[1, -n_convex:], grad2[1, -n_convex:])
            lf = local_free_space(y, self._model_obstacle_points(diffeo, sensed, y, body, convex_query),
                                  self.sensing_range, self.params.lf_disk_sides)
            if done:
                nominal = np.zeros(2)
            elif rho is None:
                e = np.array([math.cos(psi), math.sin(psi)])
                eh = jet.jacobian.dot(e)
                norm = vector_norm(eh)
                if norm > 0 and len(lf):
                    cmd = unicycle_model_command(lf, y, eh / norm, y_goal, self.params.k_linear, self.params.k_angular)
                    heading = self.params.heading_law
                    if heading == "adaptive":
                        well = condition_at_most(jet.jacobian, self.params.anisotropy_limit)
                        heading = "model" if well else "physical"
                    if heading == "model":
                        vw = pull_back_unicycle(jet, psi, cmd.v_hat, cmd.omega_hat, v_lim, w_lim)
                    else:
                        vw = pull_back_unicycle_heading(jet, psi, cmd.v_hat, cmd.angular_goal,
                                                        self.params.k_angular, v_lim, w_lim)
                    nominal = np.array(vw)
                else:
                    nominal = np.zeros(2)
            else:
                u_model = fully_actuated_model_input(lf, y, y_goal, self.params.k_linear)
                u_c = pull_back_fully_actuated(jet, u_model)
                vg = gripping_inputs(u_c, psi, rho)
                nominal = np.array(saturate_jointly(float(vg[0]), float(vg[1]), v_lim, w_lim))
        t1 = time.perf_counter()
        offsets = None
        h, grad = self.barriers(point, sensed, radius, barrier_query)
        if rho is not None and self.params.carry_barriers:
            # The carried object's own barriers, at its centre x + (r + ρ) e (a second look-ahead point).
            reach = self.robot_radius + rho
            h_obj, grad_obj = self.barriers(q[:2] + reach * ahead, sensed, rho + self.params.margin)
            offsets = np.concatenate([np.full(len(h), lookahead), np.full(len(h_obj), reach)])
            h, grad = np.concatenate([h, h_obj]), np.vstack([grad, grad_obj])
        if len(h) > self.params.n_slots:
            keep = np.argsort(h, kind="stable")[: self.params.n_slots]
            h, grad = h[keep], grad[keep]
            offsets = None if offsets is None else offsets[keep]
        if self.params.use_filter:
            filtered, status, active = self._filtered(lookahead, nominal, psi, h, grad, offsets)
        else:
            filtered, status, active = nominal.copy(), FilterStatus.OFF, False
        t2 = time.perf_counter()
        return _control_step(
            command=filtered.copy(), nominal=nominal, filtered=filtered, filter_active=active,
            filter_status=status, barrier_values=h, model_position=y, target=target.copy(),
            waypoint_index=index, arrived=done, local_free_space=lf, field_time=t1 - t0, filter_time=t2 - t1,
        )


def integrate_unicycle(pose: object, command: object, dt: float) -> np.ndarray:
    """Exact unicycle motion over ``dt`` with constant ``(v, ω)`` (a circular arc).

    ``ψ⁺ = ψ + ω dt``; ``x⁺ = x + (v/ω)(sin ψ⁺ − sin ψ)``, ``y⁺ = y − (v/ω)(cos ψ⁺ − cos ψ)``; the straight
    line ``x⁺ = x + v dt cos ψ`` in the limit ``ω → 0``.
    """
    if type(pose) is np.ndarray and pose.shape == (3,) and pose.dtype == float and type(command) is tuple \
            and len(command) == 2 and type(command[0]) is float and type(command[1]) is float:
        values = [*pose.tolist(), *command]  # a world's own pose and command: the same floats, no conversions
        shapes_ok = True
    else:
        q = np.asarray(pose, dtype=float).reshape(-1)
        u = np.asarray(command, dtype=float).reshape(-1)
        values = q.tolist() + u.tolist()
        shapes_ok = q.shape == (3,) and u.shape == (2,)
    if not shapes_ok or not all(map(math.isfinite, values)):
        raise GeometryError(f"integrate_unicycle needs a finite pose (x, y, psi) and command (v, omega), got "
                            f"{pose!r} and {command!r}")
    if not math.isfinite(dt):
        raise GeometryError(f"integrate_unicycle needs a finite time step, got dt={dt!r}")
    x, y, psi, v, w = values
    if abs(w) < 1e-9:
        return np.array([x + v * dt * math.cos(psi), y + v * dt * math.sin(psi), psi + w * dt])
    psi1 = psi + w * dt
    return np.array([x + v / w * (math.sin(psi1) - math.sin(psi)), y - v / w * (math.cos(psi1) - math.cos(psi)), psi1])
