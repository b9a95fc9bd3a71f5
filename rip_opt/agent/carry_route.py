"""Carrying through narrow passages: a route for the real footprint of robot and object, with its heading.

The paper steers the disk of radius ``r + ρ`` that circumscribes robot and held object; that disk
needs a gap of ``2(r + ρ)`` (1.3 m for ``r = 0.25``, ``ρ = 0.2``), yet the pair is only ``2r`` wide
and ``2r + 2ρ`` long and passes a door of width ``> 2 max(r, ρ)`` when it drives through straight.
When the field's drive (and the grid route of the circumscribed disk) cannot reach a release spot,
the mission runner falls back to this module.

Footprint.  At pose ``q = (x, ψ)`` the pair occupies the robot disk ``B(x, r)`` and the object disk
``B(x + (r + ρ) e(ψ), ρ)``, ``e(ψ) = (cos ψ, sin ψ)``.  It is collision-free iff
``x ∈ F_r`` and ``x + (r + ρ) e(ψ) ∈ F_ρ``, with ``F_s`` the free space of a disk of radius ``s``
(:class:`~rip_opt.world.workspace.FreeSpace`, known + sensed obstacles and the other objects' estimated
disks, each radius grown by the safety margin ``m``).

Lattice.  States are ``(i, j, k)``: the position ``x_0 + h (i, j)`` on a grid of cell ``h`` anchored
at the current position ``x_0`` (so the route starts exactly where the robot stands), and one of 16
lattice headings, the directions of the moves ``d_k ∈ {(1,0), (2,1), (1,1), (1,2), (0,1), …}``.  Two
kinds of edges, both exactly executable by the unicycle (``integrate_unicycle`` is exact for them):

* drive ``±h d_k`` along the heading (``ω = 0``): valid iff the robot's segment lies in ``F_r`` and the
  object's parallel segment in ``F_ρ`` (swept disks, :meth:`FreeSpace.segments_free`); cost
  ``h‖d_k‖ / v_max``;
* turn in place to the next heading (``v = 0``): the robot disk is static, the object's centre sweeps
  an arc of radius ``r + ρ`` of at most 26.6°, checked as ``ARC_CHORDS`` chords in the free space of
  radius ``ρ + m + s``, ``s = (r + ρ)(1 − cos(Δ/2·ARC_CHORDS))`` the chords' sagitta, so the chords'
  swept disks contain the arc's; cost ``Δψ / ω_max``.

From the current pose an initial turn (either way) reaches each lattice heading; the goal is any
state whose controlled point ``x + ρ e(ψ)`` lies within ``tolerance`` of the goal.  Dijkstra on the
lattice (:func:`scipy.sparse.csgraph.dijkstra`) returns the fastest route in time; it aligns the
heading before a narrow passage because only straight drives fit through it.

Guarantee.  Every pose of the returned route and every pose swept between two of them keeps both
disks at least ``m`` away from every obstacle of the map the route was planned in.  The executor
(:func:`carry_to`) senses before every lattice step and, when the sensed map changed or the scan
recognises another object where the route was not checked against it,
checks the rest of the route again and replans from where it stands; so every step it executes is
collision-free with margin ``m`` against everything sensed before the step starts (margin 0 when the
pair already stands within ``m`` of an obstacle at the start, e.g. after a stalled drive).  It is complete
up to the lattice: a passage the pair fits through only off the lattice's headings or cells is missed
(cell ``h ≤ 0.1`` m; a door of width ``w`` needs ``w ≥ 2(max(r, ρ) + m) + h`` to be found surely).
What was never sensed is not guaranteed: the mission runner recomputes the clearance of robot and
object against the true geometry at every step and ends a run with a collision as such.

Other objects.  The route is executed without the safety filter, so each other object ``j`` is kept out
of the disk of radius ``ρ_j + min(3 √λ_max(Σ_j), c)`` around its estimate: 3 standard deviations, at most
``c`` (``CAPS``: no bound first).  The executor checks the rest of the route again whenever one of those
disks has changed by more than ``DISK_CHANGE`` since it was planned (an object seen on the way), as it
does for a changed sensed map, and replans from where it stands.

Fallbacks, in this order, when there is no route from where the pair stands (``carry_to``):

1. *Back along its own path.*  A stalled drive leaves the pair wedged against what stopped it, where
   no first turn is free or the start itself is within the margin of an obstacle.  The runner drives
   back along the periods it drove since the grasp, each one reversed (``(−v, −ω)`` for the same period
   retraces the unicycle's exact arc), ``RETRACE_STEP`` at a time and at most ``RETRACE_DISTANCE``, and
   plans again from each pose it comes back to.  Every pose on the way back is one robot and object have
   occupied before without collision.
2. *Margin given up at a blocked start.*  With no way back and the start within the margin, the route
   is planned with clearance ≥ 0 instead of ≥ ``m`` (and the replans keep that).
3. *The spread of an unlocalised object bounded.*  An object the robot has not localised yet (its
   prior's 3 σ is ``3 · prior_std``, 0.6 m for 0.2 m) can close a whole hallway or cover the goal; the
   route is then planned with every other object's 3 σ bounded by ``CAPS[1]`` = 0.1 m, which leaves the
   disks of localised objects (3 σ below 0.1 m) as they are.  The camera is read first (what it sees
   from the stall is no longer a prior) and before every step of such a route, and the checks during
   execution use the same disks: an unlocalised object seen on the way moves its estimate and shrinks its
   spread, and a route it then blocks is planned again.
"""

from __future__ import annotations

import dataclasses
import enum
import itertools
import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from shapely.geometry.base import BaseGeometry

from rip_opt.agent.knowledge import Knowledge
from rip_opt.agent.messages import Command, Observation
from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.agent.sensed_map import SensedMap
from rip_opt.belief import Belief
from rip_opt.errors import GeometryError
from rip_opt.params.mission import MissionParams
from rip_opt.world.shapes import CircleObstacle
from rip_opt.world.workspace import FreeSpace

#: The 16 lattice moves (grid cells); their directions are the lattice headings.
LATTICE_MOVES = ((1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1),
                 (-1, 0), (-2, -1), (-1, -1), (-1, -2), (0, -1), (1, -2), (1, -1), (2, -1))
#: Chords per in-place turn between neighbouring lattice headings.
ARC_CHORDS = 4
#: Most lattice cells (positions × headings) one route may search.
MAX_STATES = 3_000_000


class CarryRouteStatus(str, enum.Enum):
    """Outcome of :func:`plan_carry_route`."""

    FOUND = "found"
    NO_ROUTE = "no_route"
    START_BLOCKED = "start_blocked"


class StepKind(str, enum.Enum):
    """A route step: turn in place or drive straight."""

    TURN = "turn"
    DRIVE = "drive"


@dataclass(frozen=True)
class CarryStep:
    """One exactly executable step: ``kind``, signed ``amount`` (rad for a turn, m for a drive), the
    pose it ends at."""

    kind: StepKind
    amount: float
    end: tuple[float, float, float]


@dataclass(frozen=True)
class CarryRoute:
    """A route for the footprint: status, the steps, the total time at full speed and the lattice size."""

    status: CarryRouteStatus
    steps: tuple[CarryStep, ...] = ()
    duration: float = math.inf
    states: int = 0

    @property
    def found(self) -> bool:
        return self.status is CarryRouteStatus.FOUND


@dataclass(frozen=True)
class Footprint:
    """Robot radius ``r``, held object radius ``ρ`` and the margin ``m`` both keep from obstacles."""

    robot_radius: float
    object_radius: float
    margin: float = 0.02

    def __post_init__(self) -> None:
        for name in ("robot_radius", "object_radius"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise GeometryError(f"footprint {name} must be positive and finite, got {value!r}")
        if not (math.isfinite(self.margin) and self.margin >= 0):
            raise GeometryError(f"footprint margin must be non-negative and finite, got {self.margin!r}")

    @property
    def reach(self) -> float:
        """Distance ``r + ρ`` from the robot's centre to the object's."""
        return self.robot_radius + self.object_radius

    def object_center(self, pose: np.ndarray) -> np.ndarray:
        q = np.asarray(pose, dtype=float)
        return q[:2] + self.reach * np.array([math.cos(q[2]), math.sin(q[2])])


def _headings() -> np.ndarray:
    return np.array([math.atan2(dy, dx) for dx, dy in LATTICE_MOVES])


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def _arc_free(object_free: FreeSpace, centers: np.ndarray, reach: float, psi0: np.ndarray,
              delta: np.ndarray) -> np.ndarray:
    """Chords of the object's arcs ``c + reach e(ψ0 + t δ)``, ``t ∈ [0, 1]``, all in ``object_free``."""
    ok = np.ones(centers.shape[0], dtype=bool)
    for c in range(ARC_CHORDS):
        a = psi0 + delta * (c / ARC_CHORDS)
        b = psi0 + delta * ((c + 1) / ARC_CHORDS)
        pa = centers + reach * np.column_stack([np.cos(a), np.sin(a)])
        pb = centers + reach * np.column_stack([np.cos(b), np.sin(b)])
        idx = np.flatnonzero(ok)
        if idx.size == 0:
            break
        ok[idx] = object_free.segments_free(pa[idx], pb[idx])
    return ok


def footprint_spaces(boundary: BaseGeometry, obstacles: Sequence[BaseGeometry], footprint: Footprint,
                     max_turn: float = math.atan2(1.0, 2.0)) -> tuple[FreeSpace, FreeSpace]:
    """``F_{r+m}`` and ``F_{ρ+m+s}`` (``s`` the sagitta of a chord of a turn, module docstring)."""
    sagitta = footprint.reach * (1.0 - math.cos(max_turn / (2 * ARC_CHORDS)))
    robot = FreeSpace(boundary, obstacles, footprint.robot_radius + footprint.margin)
    obj = FreeSpace(boundary, obstacles, footprint.object_radius + footprint.margin + sagitta)
    return robot, obj


def plan_carry_route(robot_free: FreeSpace, object_free: FreeSpace, footprint: Footprint, start_pose: object,
                     goal: object, tolerance: float, v_max: float, omega_max: float,
                     resolution: float = 0.1) -> CarryRoute:
    """The fastest lattice route (module docstring) from ``start_pose`` until ``x + ρ e(ψ)`` is within
    ``tolerance`` of ``goal``.

    Parameters
    ----------
    robot_free, object_free : FreeSpace
        ``F_{r+m}`` and ``F_{ρ+m+s}`` (:func:`footprint_spaces`).
    footprint : Footprint
        Radii and margin.
    start_pose : (float, float, float)
        Where the robot stands.
    goal : (float, float)
        Goal of the controlled point ``x + ρ e(ψ)``.
    tolerance : float
        Arrival tolerance (m); must exceed ``h / √2 `` for a goal anywhere to be reachable.
    v_max, omega_max : float
        Speed limits (the edge costs are times).
    resolution : float
        Grid cell ``h`` (m).

    Returns
    -------
    CarryRoute
        Status ``found`` with the steps, ``start_blocked`` when the start pose itself is not free, or
        ``no_route``.
    """
    q0 = np.asarray(start_pose, dtype=float).reshape(3)
    g = np.asarray(goal, dtype=float).reshape(2)
    h = float(resolution)
    if not (h > 0 and tolerance > 0 and v_max > 0 and omega_max > 0):
        raise GeometryError("plan_carry_route needs positive resolution, tolerance, v_max and omega_max")
    rho, reach = footprint.object_radius, footprint.reach
    xmin, ymin, xmax, ymax = robot_free.region.bounds if not robot_free.is_empty else (0.0, 0.0, 0.0, 0.0)
    if robot_free.is_empty:
        return CarryRoute(CarryRouteStatus.NO_ROUTE)
    i_lo, i_hi = math.floor((xmin - q0[0]) / h), math.ceil((xmax - q0[0]) / h)
    j_lo, j_hi = math.floor((ymin - q0[1]) / h), math.ceil((ymax - q0[1]) / h)
    nx_, ny_ = i_hi - i_lo + 1, j_hi - j_lo + 1
    headings = _headings()
    n_k = headings.size
    if nx_ * ny_ * n_k > MAX_STATES:
        raise GeometryError(f"carry route lattice of {nx_ * ny_ * n_k:,} states exceeds {MAX_STATES:,}; "
                            f"raise the resolution (now {h:g} m)")
    ii, jj = np.meshgrid(np.arange(i_lo, i_hi + 1), np.arange(j_lo, j_hi + 1), indexing="ij")
    cells = np.column_stack([ii.ravel(), jj.ravel()])
    points = q0[:2] + h * cells
    robot_ok = robot_free.contains(points)
    n_cells = points.shape[0]
    unit = np.column_stack([np.cos(headings), np.sin(headings)])

    def node(cell: np.ndarray, k: int | np.ndarray) -> np.ndarray:
        return np.asarray(cell * n_k + k)

    obj_ok = np.zeros((n_cells, n_k), dtype=bool)
    where = np.flatnonzero(robot_ok)
    for k in range(n_k):
        obj_ok[where, k] = object_free.contains(points[where] + reach * unit[k])
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    costs: list[np.ndarray] = []
    cell_index = -np.ones((nx_, ny_), dtype=int)
    cell_index[cells[:, 0] - i_lo, cells[:, 1] - j_lo] = np.arange(n_cells)
    for k, (dx, dy) in enumerate(LATTICE_MOVES):
        src = np.flatnonzero(obj_ok[:, k])
        ti, tj = cells[src, 0] - i_lo + dx, cells[src, 1] - j_lo + dy
        inside = (ti >= 0) & (ti < nx_) & (tj >= 0) & (tj < ny_)
        src, ti, tj = src[inside], ti[inside], tj[inside]
        dst = cell_index[ti, tj]
        both = obj_ok[dst, k]
        src, dst = src[both], dst[both]
        if src.size:
            free = robot_free.segments_free(points[src], points[dst])
            off = reach * unit[k]
            free[free] = object_free.segments_free(points[src[free]] + off, points[dst[free]] + off)
            src, dst = src[free], dst[free]
            cost = h * math.hypot(dx, dy) / v_max
            # A drive is reversible (forward along d_k one way, backward the other).
            rows += [node(src, k), node(dst, k)]
            cols += [node(dst, k), node(src, k)]
            costs += [np.full(src.size, cost)] * 2
        k2 = (k + 1) % n_k
        delta = _wrap(float(headings[k2] - headings[k]))
        turn = np.flatnonzero(obj_ok[:, k] & obj_ok[:, k2])
        if turn.size:
            ok = _arc_free(object_free, points[turn], reach, np.full(turn.size, headings[k]),
                           np.full(turn.size, delta))
            turn = turn[ok]
            cost = abs(delta) / omega_max
            rows += [node(turn, k), node(turn, k2)]
            cols += [node(turn, k2), node(turn, k)]
            costs += [np.full(turn.size, cost)] * 2
    # The start: the exact pose, then a turn either way to each lattice heading.
    start_cell = int(cell_index[-i_lo, -j_lo])
    n_states = n_cells * n_k
    source = n_states
    if not robot_ok[start_cell] or not object_free.contains(footprint.object_center(q0)[None, :])[0]:
        return CarryRoute(CarryRouteStatus.START_BLOCKED, states=n_states)
    first_turns: dict[int, float] = {}
    for k in range(n_k):
        if not obj_ok[start_cell, k]:
            continue
        ccw = (headings[k] - q0[2]) % (2 * math.pi)
        for delta in (ccw, ccw - 2 * math.pi):
            chords = max(1, math.ceil(abs(delta) / (headings[1] - headings[0]) + 1e-9))
            cuts = np.linspace(0.0, delta, chords + 1)
            clear = all(_arc_free(object_free, points[start_cell][None, :], reach, np.array([q0[2] + a]),
                               np.array([b - a]))[0] for a, b in itertools.pairwise(cuts))
            if clear and (k not in first_turns or abs(delta) < abs(first_turns[k])):
                first_turns[k] = float(delta)
    if not first_turns:
        return CarryRoute(CarryRouteStatus.NO_ROUTE, states=n_states)
    rows.append(np.full(len(first_turns), source))
    cols.append(node(np.full(len(first_turns), start_cell), np.array(list(first_turns))))
    costs.append(np.array([abs(d) / omega_max + 1e-9 for d in first_turns.values()]))
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    w = np.concatenate(costs)
    from scipy.sparse import coo_matrix  # imported on first use (import time of the package)
    from scipy.sparse.csgraph import dijkstra

    graph = coo_matrix((w, (r, c)), shape=(n_states + 1, n_states + 1)).tocsr()
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    controlled = points[:, None, :] + rho * unit[None, :, :]
    near = np.linalg.norm(controlled - g, axis=2) <= tolerance
    near &= obj_ok
    goals = np.flatnonzero(near.ravel())
    if goals.size == 0 or not np.isfinite(dist[goals]).any():
        return CarryRoute(CarryRouteStatus.NO_ROUTE, states=n_states)
    best = int(goals[np.argmin(dist[goals])])
    chain = [best]
    while chain[-1] != source:
        chain.append(int(pred[chain[-1]]))
    chain.reverse()
    steps: list[CarryStep] = []
    k_first = chain[1] % n_k
    pose = (float(q0[0]), float(q0[1]), float(headings[k_first]))
    if abs(first_turns[k_first]) > 0:
        steps.append(CarryStep(StepKind.TURN, first_turns[k_first], pose))
    for a, b in itertools.pairwise(chain[1:]):
        ca, ka = divmod(a, n_k)
        cb, kb = divmod(b, n_k)
        end = (float(points[cb, 0]), float(points[cb, 1]), float(headings[kb]))
        if ka != kb:
            steps.append(CarryStep(StepKind.TURN, _wrap(float(headings[kb] - headings[ka])), end))
        else:
            delta_xy = points[cb] - points[ca]
            sign = 1.0 if float(delta_xy @ unit[ka]) >= 0 else -1.0
            steps.append(CarryStep(StepKind.DRIVE, sign * float(np.linalg.norm(delta_xy)), end))
    return CarryRoute(CarryRouteStatus.FOUND, tuple(steps), float(dist[best]), n_states)


def route_still_free(robot_free: FreeSpace, object_free: FreeSpace, footprint: Footprint, start_pose: object,
                     steps: tuple[CarryStep, ...]) -> bool:
    """Whether every step of ``steps`` from ``start_pose`` is still free in the given spaces."""
    pose: np.ndarray = np.asarray(start_pose, dtype=float).reshape(3)
    reach = footprint.reach
    for step in steps:
        end = np.asarray(step.end, dtype=float)
        if step.kind is StepKind.DRIVE:
            off = reach * np.array([math.cos(pose[2]), math.sin(pose[2])])
            if not (robot_free.segments_free(pose[None, :2], end[None, :2])[0]
                    and object_free.segments_free(pose[None, :2] + off, end[None, :2] + off)[0]):
                return False
        else:
            chords = max(1, math.ceil(abs(step.amount) / (math.pi / 8)))
            angles = np.linspace(0.0, step.amount, chords + 1)
            for a, b in itertools.pairwise(angles):
                if not _arc_free(object_free, pose[None, :2], reach, np.array([pose[2] + a]),
                                 np.array([b - a]))[0]:
                    return False
        pose = end
    return True


def execute_step(step: CarryStep, runner: CarryRunner, dt: float, v_max: float,
                 omega_max: float, hold_limit: float = math.inf) -> Generator[Command, Observation, bool]:
    """Drive or turn by exactly ``step.amount`` with commands within the limits (the last one shortened).

    A period the runner held back (``runner.held_back``: a team robot's guard braked it, docs/concepts/teams.md)
    does not count; after ``hold_limit`` seconds held back the step gives up and returns False."""
    remaining = abs(step.amount)
    sign = 1.0 if step.amount >= 0 else -1.0
    limit = omega_max if step.kind is StepKind.TURN else v_max
    held = 0.0
    while remaining > 1e-12:
        rate = min(limit, remaining / dt)
        if step.kind is StepKind.TURN:
            yield from runner.apply(0.0, sign * rate)
        else:
            yield from runner.apply(sign * rate, 0.0)
        if getattr(runner, "held_back", False):
            held += dt
            if held > hold_limit:
                return False
            continue
        remaining -= rate * dt
    return True


class CarryRunner(Protocol):
    """What :func:`carry_to` needs of the agent: its map, belief, pose and what it holds, a scan, a period."""

    knowledge: Knowledge
    params: MissionParams
    pose: np.ndarray
    holding: int | None
    radii: np.ndarray
    names: tuple[str, ...]
    notes: list[str]
    belief: Belief
    memory: SensedMap

    def sense(self) -> object: ...

    def apply(self, v: float, omega: float) -> Generator[Command, Observation, None]: ...

    def retrace(self, distance: float) -> Generator[Command, Observation, float]: ...

    def measure(self) -> Generator[Command, Observation, set[int]]: ...


def _others(runner: CarryRunner, cap: float) -> np.ndarray:
    """``(n, 3)``: centre and radius ``ρ_j + min(3 √λ_max(Σ_j), cap)`` of every object but the held one, then
    the disk of each object the last range scan recognised, where the scan saw it (an object found away from
    its estimate, beyond the 3-σ disk, is where the scan says)."""
    belief = runner.belief
    rows = [(*belief.mean[j], float(runner.radii[j]) + min(3.0 * math.sqrt(max(float(np.linalg.eigvalsh(
                belief.marginal_cov(j))[-1]), 0.0)), cap))
            for j in range(len(runner.names)) if j != runner.holding]
    held = None if runner.holding is None else runner.names[runner.holding]
    rows += [(*seen.center, seen.radius + 0.001) for name, seen in sorted(runner.memory.scanned_objects().items())
             if name != held]
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def _spaces(runner: CarryRunner, footprint: Footprint, others: np.ndarray) -> tuple[FreeSpace, FreeSpace, int]:
    memory = runner.memory
    disks = [CircleObstacle(f"disk {k} of another object", (float(x), float(y)), float(radius))
             for k, (x, y, radius) in enumerate(others)]
    obstacles = [o.geometry for o in (*runner.knowledge.workspace.obstacles, *memory.planning_obstacles(), *disks)]
    robot_free, object_free = footprint_spaces(runner.knowledge.workspace.boundary_geometry, obstacles, footprint)
    return robot_free, object_free, int(memory.map_version)


#: The bound (m) on the 3 σ each other object's estimated disk is grown by, in the order tried (module
#: docstring, "Fallbacks").
CAPS = (math.inf, 0.1)
#: A change of an other object's disk (centre or radius, m) that makes the executor check the rest again.
DISK_CHANGE = 0.01
#: How far the pair drives back along its own path before each new try, and at most in all (m).
RETRACE_STEP = 0.25
RETRACE_DISTANCE = 1.0


def _plan(runner: CarryRunner, footprint: Footprint, cap: float, goal: np.ndarray, tolerance: float,
          resolution: float) -> tuple[CarryRoute, np.ndarray, int]:
    """One route from where the robot stands, the others kept 3 σ off, at most ``cap``."""
    robot = runner.knowledge.robot
    others = _others(runner, cap)
    robot_free, object_free, version = _spaces(runner, footprint, others)
    route = plan_carry_route(robot_free, object_free, footprint, runner.pose, goal, tolerance,
                             robot.v_max, robot.omega_max, resolution)
    return route, others, version


def carry_to(runner: CarryRunner, goal: np.ndarray, tolerance: float,
             max_replans: int = 5) -> Generator[Command, Observation, Outcome]:
    """Carry the held object along a footprint route (module docstring) until ``x + ρ e(ψ)`` is within
    ``tolerance`` of ``goal``; replans when a newly sensed obstacle or a changed estimate blocks the rest of
    the route.  Without a route from where it stands, the pair first drives back along its own path
    (:meth:`CarryRunner.retrace`) and tries again, then keeps the other objects at most ``CAPS[1]`` farther off
    than their estimated disks."""
    assert runner.holding is not None
    robot = runner.knowledge.robot
    margin = runner.knowledge.controller.margin
    base = Footprint(robot.radius, float(runner.radii[runner.holding]), margin)
    resolution = min(0.1, max(0.04, min(base.robot_radius, base.object_radius) / 2.0))
    dt = runner.params.dt
    tolerance = max(tolerance, resolution)
    for attempt in range(max_replans + 1):
        cap, footprint = CAPS[0], base
        route, others, version = _plan(runner, footprint, cap, goal, tolerance, resolution)
        back = 0.0
        while not route.found and back < RETRACE_DISTANCE:
            came = yield from runner.retrace(min(RETRACE_STEP, RETRACE_DISTANCE - back))
            if came <= 0.0:
                break
            back += came
            route, others, version = _plan(runner, footprint, cap, goal, tolerance, resolution)
        if back > 0.0:
            runner.notes.append(f"drove {back:.2f} m back along the path for a footprint route "
                                f"({'found' if route.found else 'none there'})")
        for cap in CAPS:
            if cap != CAPS[0]:
                yield from runner.measure()  # what the camera sees from here is no longer a prior
                route, others, version = _plan(runner, footprint, cap, goal, tolerance, resolution)
            if route.status is CarryRouteStatus.START_BLOCKED and footprint.margin > 0:
                # The pair stands within the margin of an obstacle with no way back (a stalled drive ends
                # close to one): plan with clearance ≥ 0 instead of ≥ m, and keep that for the replans.
                footprint = base = dataclasses.replace(footprint, margin=0.0)
                route, others, version = _plan(runner, footprint, cap, goal, tolerance, resolution)
            if route.found:
                break
        if not route.found:
            return Outcome.failure(FailureKind.NO_ROUTE,
                                   f"no route for robot and object with their heading ({route.status.value})")
        runner.notes.append(f"carrying along a {len(route.steps)}-step footprint route "
                            f"({route.duration:.1f} s, attempt {attempt + 1}, the others kept 3 σ off"
                            f"{'' if math.isinf(cap) else f', at most {cap:g} m'})")
        blocked = False
        for index, step in enumerate(route.steps):
            runner.sense()
            if math.isfinite(cap):  # a bounded spread holds only with the camera read on the way
                yield from runner.measure()
            now = _others(runner, cap)
            moved = now.shape != others.shape or bool(np.any(np.abs(now - others) > DISK_CHANGE))
            if runner.memory.map_version != version or moved:
                others = now
                robot_free, object_free, version = _spaces(runner, footprint, others)
                if not route_still_free(robot_free, object_free, footprint, runner.pose, route.steps[index:]):
                    blocked = True
                    break
            done = yield from execute_step(step, runner, dt, robot.v_max, robot.omega_max, runner.params.stall_time)
            if not done:
                blocked = True
                break
        if not blocked:
            return Outcome.success()
    return Outcome.failure(FailureKind.NO_ROUTE, f"the footprint route was blocked {max_replans + 1} times")
