"""A certified lower bound on the informative cost and on the horizon (issue 18).

Problem (the planner's, :mod:`rip_opt.informative.planner`): paths ``w(0..F)``, ``w(0) = x0``, moves
``‖w(k+1) − w(k)‖ ≤ δ`` (``δ`` = ``step``: the longest input of the tree, or the refinement's step),
every segment in the free space ``F`` of the robot's disk, measurements at every waypoint, cost
``J = Σ_{k=0}^{F} det Σ_i(k+1)``, feasible iff ``det Σ_i(F+1) ≤ ε``.

**Information form.**  The camera noise is isotropic, ``R_j(x) = s_j(x)² I₂`` with
``s_j(x) = σ0 + κ ‖x − μ_j‖``, and a reading of ``j`` is taken iff ``x`` sees ``μ_j`` (range and line of
sight, judged at the mean).  The Riccati map is the Kalman update of a linear model with known noise, so
in information form ``Ω(k+1) = Ω0 + Σ_j A_j(k) E_j E_jᵀ`` with ``Ω0 = Σ0⁻¹``, ``E_j`` the 2 columns of
object ``j`` and ``A_j(k) = Σ_{m=0}^{k} v_j(w(m)) a_j(w(m))``, ``a_j(x) = 1/s_j(x)²``.

**Reach.**  ``w(m)`` is the end of a path in ``F`` of length ``≤ m δ`` from ``x0``.  Let ``D ⊇ F`` be
the workspace eroded by ``r`` minus the planning obstacles dilated by polygons inscribed in their
``r``-neighbourhoods (round joins of 4 chords per quarter circle, vertices on the circle of radius
``r (1 − 10⁻⁶)``: every chord lies inside the open ``r``-neighbourhood, so ``D``'s obstacles lie inside
``F``'s blocked set; a finer polygon gives a smaller ``D``, hence a larger ``g``), and ``g`` the geodesic
distance in ``D`` from ``x0`` (only the component of ``x0`` is reachable; with more than
``max_vertices`` vertices the obstacles are dropped and ``g`` is the Euclidean distance, weaker but
still valid).  A shortest path in ``D`` is a polyline from ``x0`` through vertices of ``D``; at each
vertex it turns round ``D``'s boundary, so the segment leaving a vertex ``c`` lies on a line that leaves
both ring neighbours of ``c`` on one side (otherwise the corner could be cut).  ``g`` at the vertices is
therefore exactly Dijkstra over the *reduced* visibility graph: every segment from ``x0`` to a vertex,
and from a vertex ``c`` only the segments supporting ``D``'s boundary at ``c``, kept when ``D`` covers
them.  The last node ``v`` of a shortest path to ``w(m)`` sees ``w(m)`` within ``D``, so
``w(m) ∈ Vis(v) ∩ B(v, m δ − g(v))`` for some node ``v``.  ``Vis(v)`` is a superset of what ``v`` sees:
the complement of ``hidden(v)``, the union of (i) the shadow of every grown obstacle ``O`` that ``v``
does not touch — for a convex ``O`` at distance ``ρ > 0`` the shadow ``{v + t (o − v) : o ∈ O, t ≥ 1}``
is convex, so the convex hull of ``O`` and ``v + T (O − v)`` with ``T = depth/ρ`` lies inside it and
holds all of it within ``depth`` (the workspace's diameter) of ``v``; other obstacles use the polygons
of :mod:`rip_opt.informative.visibility`, which lie inside their shadows — and (ii) for a convex
obstacle ``v`` lies on, the open cone of its interior directions at ``v`` (a segment into it enters the
obstacle at once).  ``w(m)`` also lies in the component ``F0`` of ``F`` that holds ``x0``, and a reading
of ``j`` needs ``w(m) ∈ S_j = F0 ∩ B(μ_j, range) ∖ shadows(μ_j)`` (the polygons of
:mod:`rip_opt.informative.visibility` lie inside the true shadows, so ``S_j`` contains every viewpoint).
Hence

    a_j(w(m)) v_j(w(m)) ≤ ā_j(m) := a_j at the distance d_j(m) = min_v dist(μ_j, S_j ∩ Vis(v) ∩ B(v, m δ − g(v))),

(0 when every such set is empty; ``m = 0`` is evaluated exactly at ``x0``) and ``A_j(k) ≤ Ā_j(k) = Σ_{m ≤ k} ā_j(m)``.
Disks are polygons circumscribing the circles, so every set above only grows; the range disk's polygon
reaches up to ``range (1/cos(π/64) − 1)`` beyond the circle, where no reading is taken, so a
``d_j(m) > range`` counts as no reading (``ā_j(m) = 0``).  The start-independent part — ``D``, the graph
between its vertices, ``hidden(v)`` for its vertices — is a :class:`BoundDomain`; a :class:`BoundCache`
reuses it across calls in the same workspace (same obstacles and radius).

Known looseness: the reach treats ``w(m)`` as any point of geodesic distance ``≤ m δ``, while a path is
``m`` straight chords; round a wall end a chord path needs more.  On hard instance 15 the bound lets
the target be read after 5 moves, but no path of 5 moves ``≤ 0.5`` m does it (the corner of each of
the two wall ends costs a little), and that one step's prior ``det Σ`` is 19 % of the cost.  With
correlated priors the bound also takes every object's best reading at every step separately, though one path
cannot collect them all (hard instance 23: the target is readable after 5 moves only over the top of
the wall, the other objects only below it).  :meth:`BoundModel.tighten` removes both: it splits the
paths at the target's first reading and bounds each case over the chord tube of
:mod:`rip_opt.informative.chord_reach` (the planner calls it when the plain bound leaves a gap).

**Per-step bound.**  ``Ω(k+1) ⪯ Ω̄(k+1) = Ω0 + Σ_j Ā_j(k) E_j E_jᵀ``, inversion reverses the Loewner
order, a principal block keeps it and ``det`` is monotone on positive definite matrices, so

    det Σ_i(k+1) ≥ L_k := det [Ω̄(k+1)⁻¹]_ii      for every feasible path and every k ≤ F.

``L_k`` does not increase with ``k``.  **Horizon**: a feasible path has ``L_F ≤ det Σ_i(F+1) ≤ ε``, so
``F ≥ F_min = min{k : L_k ≤ ε}``.  **Cost**: ``J ≥ Σ_{k=0}^{F} L_k ≥ Σ_{k=0}^{F_min} L_k = LB`` (all terms
positive).  When the reach stops growing (``d_j(m)`` constant from some ``m`` on), ``Ā_j`` grows linearly
and ``L_k`` has the limit ``det (Ω0_RR + …)⁻¹_ii`` with the objects ``J`` still read removed from ``R``
(their information → ∞); if that limit exceeds ``ε`` no path of any horizon is feasible: ``LB = ∞``.

The same construction started at another node (its covariance, its position, Euclidean reach)
bounds that node's cost-to-go; :meth:`BoundModel.cost_to_go` is the cheap form the tree uses.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.belief import Belief, Camera
from rip_opt.errors import PlanningError
from rip_opt.informative.bound_geometry import MAX_VERTICES as MAX_VERTICES
from rip_opt.informative.bound_geometry import BoundCache as BoundCache
from rip_opt.informative.bound_geometry import BoundDomain as BoundDomain
from rip_opt.informative.bound_geometry import (
    _component,
    geodesic_nodes,
    viewpoint_sets,
    visible_pieces,
)
from rip_opt.informative.bound_geometry import build_domain as build_domain
from rip_opt.informative.chord_reach import CELL, MAX_CELLS, ChordTube, chord_tube, enclosing_buffer, enclosing_reach
from rip_opt.informative.model import PlanningWorld, build_world
from rip_opt.world.geometry import box_gaps_squared
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace

#: Longest horizon the bound sums explicitly (beyond it the partial sum is reported, still a bound).
MAX_HORIZON = 100_000


class BoundStatus(str, enum.Enum):
    """Whether some path can localise the target at all."""

    FINITE = "finite"
    """``F_min`` exists; ``value`` bounds the cost of every feasible path."""
    INFEASIBLE = "infeasible"
    """No path of any horizon reaches ``det Σ_i ≤ ε``: ``value = ∞`` (a proof, module docstring)."""
    HORIZON_CAP = "horizon_cap"
    """``F_min`` exceeds the horizon the caller allows (``max_depth``): infeasible under that cap."""


@dataclass(frozen=True, eq=False)
class LowerBound:
    r"""The bound of the module docstring.

    ``value`` = $LB$ (``inf`` when infeasible), ``horizon`` = $F_\min$ (``None`` when infeasible),
    ``per_step`` = $L_0, \dots, L_{F_\min}$, ``readings`` ``(F_min+1, N)`` = the $\bar a_j(m)$ used.
    """

    value: float
    horizon: int | None
    status: BoundStatus
    per_step: np.ndarray = field(default_factory=lambda: np.zeros(0))
    readings: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    reason: str = ""
    time: float = 0.0
    geodesic: bool = True

    @property
    def finite(self) -> bool:
        return self.status is BoundStatus.FINITE

    def gap(self, cost: float) -> float:
        """The certified gap ``J / LB`` (``inf`` when the bound is 0 or infinite, nan for an infinite cost)."""
        if not math.isfinite(cost):
            return math.nan
        if not (math.isfinite(self.value) and self.value > 0):
            return math.inf
        return float(cost / self.value)


def _marginal_dets(omega0: np.ndarray, info: np.ndarray, target: int) -> np.ndarray:
    """``det [(Ω0 + diag(info ⊗ I₂))⁻¹]_ii`` for every row of ``info`` ``(K, N)``."""
    n = omega0.shape[0] // 2
    if n == 1:
        o = omega0
        t = info[:, 0]
        return 1.0 / ((o[0, 0] + t) * (o[1, 1] + t) - o[0, 1] * o[1, 0])
    mats = np.broadcast_to(omega0, (info.shape[0], 2 * n, 2 * n)).copy()
    idx = np.arange(2 * n)
    mats[:, idx, idx] += np.repeat(info, 2, axis=1)
    sl = slice(2 * target, 2 * target + 2)
    cov = np.linalg.inv(mats)[:, sl, sl]
    return cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] * cov[:, 1, 0]


def _with_cap(caps: np.ndarray | None, upto: int, n_obj: int, limits: Mapping[tuple[int, int], float]) -> np.ndarray:
    """``caps`` extended to ``upto + 1`` rows (``inf`` for none) with ``limits[(k, j)]`` applied (the smaller wins)."""
    out: np.ndarray = np.full((upto + 1, n_obj), math.inf)
    if caps is not None:
        rows = min(caps.shape[0], upto + 1)
        out[:rows] = caps[:rows]
        if caps.shape[0] > upto + 1:
            out = np.vstack([out, caps[upto + 1:]])
    for (k, j), value in limits.items():
        out[k, j] = min(out[k, j], value)
    return out


class BoundModel:
    """The geometry of the bound for one planning world and belief (module docstring).

    ``start`` must lie in the free space; ``step`` is ``δ``.  Build once per planning call, then
    :meth:`bound` (from the start) and :meth:`cost_to_go` (from tree nodes).  ``cache`` (a
    :class:`BoundCache`) reuses the start-independent geometry of earlier calls in the same workspace.
    """

    def __init__(self, world: PlanningWorld, boundary: BaseGeometry, start: np.ndarray, belief: Belief,
                 target: int, camera: Camera, step: float, *, max_vertices: int = MAX_VERTICES,
                 cache: BoundCache | None = None) -> None:
        if not (math.isfinite(step) and step > 0):
            raise PlanningError(f"the bound needs a positive step, got {step}")
        point = np.asarray(start, dtype=float).reshape(-1)
        if point.shape != (2,) or not np.all(np.isfinite(point)):
            raise PlanningError(f"the bound needs a finite start (x, y), got {start!r}")
        if not bool(world.tree_space.contains(point[None, :])[0]):
            raise PlanningError(f"start {point.tolist()} is not in free space; the bound needs a free start")
        self.camera = camera
        self.sight = world.sight
        self.step = float(step)
        self.target = target
        self.start = point
        self.means = np.asarray(belief.mean, dtype=float)
        self.n_obj = belief.n_objects
        self.omega0 = np.linalg.inv(np.asarray(belief.covariance, dtype=float))
        self.omega0 = 0.5 * (self.omega0 + self.omega0.T)
        region = world.tree_space.region
        self.free0 = _component(region, self.start)
        obstacles = [g for g in world.obstacle_geometries if not g.is_empty]
        # viewpoint sets S_j
        # with a block-diagonal belief Σ_i depends on the target's readings alone: the others are skipped
        # (their information cannot enter L_k); with a joint one every object counts
        wanted = {target} if belief.is_block_diagonal else set(range(self.n_obj))
        self.viewpoints = viewpoint_sets(self.free0, obstacles, self.means, wanted, camera.sensing_range)
        self.best_distance = np.array([float(shapely.distance(Point(*self.means[j]), s)) if not s.is_empty
                                       else math.inf for j, s in enumerate(self.viewpoints)])
        # the domain D ⊇ F of the geodesic distance: the boundary eroded by r and the planning obstacles dilated
        # by polygons inscribed in their r-disks (so D's obstacles lie inside F's blocked set); it depends on
        # neither the start nor the belief, so a cache can carry it from call to call
        radius = world.tree_space.radius
        dom = (cache.domain(boundary, obstacles, radius, max_vertices) if cache is not None
               else build_domain(boundary, obstacles, radius, max_vertices))
        self.domain = dom
        graph = geodesic_nodes(dom, self.start, radius)
        self.geodesic = graph.geodesic
        self.nodes = graph.nodes
        self.node_dist = graph.node_dist
        #: per node, the region it cannot see (``None`` for nodes out of reach): ``Vis(v)`` is its complement
        self.hidden = graph.hidden
        self._sets = visible_pieces(self.viewpoints, graph, self.means)
        # from this many moves on every set is within reach: the readings no longer change
        fars = [self.node_dist[k] + far for sets in self._sets for k, _, far, _ in sets]
        self.saturation_step = math.ceil(max(fars) / self.step) + 1 if fars else 1
        self.limit_distance = np.array([min((d for _, _, _, d in sets), default=math.inf) for sets in self._sets])

    # ------------------------------------------------------------------ readings
    def _reading(self, distance: np.ndarray) -> np.ndarray:
        """``a_j = 1/(σ0 + κ d)²`` (0 where ``d`` is infinite)."""
        d = np.asarray(distance, dtype=float)
        out = np.zeros_like(d)
        ok = np.isfinite(d)
        out[ok] = 1.0 / (self.camera.sigma0 + self.camera.kappa * d[ok]) ** 2
        return out

    def step_distances(self, steps: np.ndarray) -> np.ndarray:
        """``d_j(m)`` ``(len(steps), N)`` for ``m ≥ 1`` (module docstring)."""
        m = np.asarray(steps, dtype=float).reshape(-1)
        out = np.full((m.size, self.n_obj), math.inf)
        for j in range(self.n_obj):
            sets = self._sets[j]
            if not sets:
                continue
            ks = np.array([k for k, _, _, _ in sets])
            geoms = np.array([g for _, g, _, _ in sets], dtype=object)
            far = np.array([f for _, _, f, _ in sets])
            whole_distance = np.array([d for _, _, _, d in sets])
            radius = m[None, :] * self.step - self.node_dist[ks][:, None]          # (sets, steps)
            d = np.full(radius.shape, math.inf)
            whole = radius >= far[:, None]
            d[whole] = np.broadcast_to(whole_distance[:, None], radius.shape)[whole]
            rows, cols = np.nonzero((radius >= 0) & ~whole)
            if rows.size:
                # regular 64-gons of circumradius r / cos(π/64): they contain the disks of radius r
                disks = enclosing_buffer(shapely.points(self.nodes[ks[rows]]), radius[rows, cols])
                cut = shapely.intersection(geoms[rows], disks)
                dist = np.asarray(shapely.distance(Point(*self.means[j]), cut), dtype=float)
                d[rows, cols] = np.where(np.asarray(shapely.is_empty(cut), dtype=bool), math.inf, dist)
            # both are lower bounds on the distance from μ_j to the exact set: keep the larger
            centre = np.hypot(*(self.means[j] - self.nodes[ks]).T)
            d = np.where(radius >= 0, np.maximum(d, centre[:, None] - radius), math.inf)
            out[:, j] = np.min(d, axis=0)
        # a reading needs d ≤ range: a nearest point beyond it lies in the sliver between the range circle and
        # its circumscribed polygon, where no reading is taken
        out[out > self.camera.sensing_range * (1 + 1e-9)] = math.inf
        return out

    def readings(self, k_max: int) -> np.ndarray:
        """``ā_j(m)`` for ``m = 0..k_max`` ``(k_max+1, N)``; row 0 is the exact reading at the start."""
        seen = self.camera.visibility(self.start[None, :], self.means, self.sight)[0]
        rows = [self._reading(np.where(seen, np.linalg.norm(self.means - self.start, axis=1), math.inf))]
        if k_max >= 1:
            rows.append(self._reading(self.step_distances(np.arange(1, k_max + 1))))
        return np.vstack(rows)

    # ------------------------------------------------------------------ chord reach (tighten)
    def geodesic_reach(self, moves: int, window: BaseGeometry) -> BaseGeometry:
        """``G_k ∩ window``: the points of ``window`` within geodesic distance ``k δ`` of the start as the bound
        sees them, ``∪_v Vis(v) ∩ B(v, k δ − g(v))`` (module docstring; a superset of the true set)."""
        radius = moves * self.step - self.node_dist
        ok = np.flatnonzero(np.isfinite(radius) & (radius >= 0))
        if ok.size == 0 or window.is_empty:
            return Polygon()
        # a node whose disk cannot reach the window's box adds an empty piece: it is left out before the overlays
        radii = np.maximum(radius[ok], 1e-9)
        nodes = self.nodes[ok]
        reach = enclosing_reach(radii) * (1 + 1e-9) + 1e-12
        near = box_gaps_squared(nodes[:, 0], nodes[:, 1], nodes[:, 0], nodes[:, 1], *window.bounds) <= reach * reach
        ok, radii = ok[near], radii[near]
        if ok.size == 0:
            return Polygon()
        disks = enclosing_buffer(shapely.points(self.nodes[ok]), radii)
        cut = shapely.intersection(disks, window)
        hidden = self.hidden[ok]
        has = np.array([h is not None and not h.is_empty for h in hidden], dtype=bool)
        if np.any(has):
            cut[has] = shapely.difference(cut[has], np.asarray(hidden[has], dtype=object))
        cut = cut[~np.asarray(shapely.is_empty(cut), dtype=bool)]
        return shapely.union_all(cut) if cut.size else Polygon()

    def tube(self, target_set: BaseGeometry, moves: int, *, cell: float = CELL,
             max_cells: int = MAX_CELLS, deadline: float = math.inf) -> ChordTube:
        """The chord tube of :mod:`rip_opt.informative.chord_reach` for the paths that are in
        ``target_set`` after ``moves ≥ 1`` moves (empty and incomplete when the bound has no domain ``D``).
        Raises :class:`PlanningError` for fewer moves or a cell side that is not positive and finite."""
        if not (isinstance(moves, int | np.integer) and moves >= 1):
            raise PlanningError(f"a chord tube needs at least one move, got {moves!r}")
        if not (math.isfinite(cell) and cell > 0):
            raise PlanningError(f"the tube's cell side must be positive and finite, got {cell}")
        if max_cells < 1:
            raise PlanningError(f"max_cells must be at least 1, got {max_cells}")
        dom = self.domain
        if not (self.geodesic and dom.usable):
            return ChordTube((), False, 0)
        start_hidden = self.hidden[0] if self.hidden[0] is not None else Polygon()
        return chord_tube(self.start, self.step, target_set, moves, free=self.free0, start_hidden=start_hidden,
                          geodesic_reach=self.geodesic_reach, blockers=dom.blockers, convex=dom.convex,
                          depth=dom.depth, cell=cell, max_cells=max_cells, deadline=deadline)

    def tighten(self, epsilon: float, *, max_depth: int | None = None, splits: int = 1, max_tubes: int = 4,
                cell: float = CELL, max_cells: int = MAX_CELLS, max_seconds: float | None = None,
                base: LowerBound | None = None) -> LowerBound:
        r"""The bound of :meth:`bound`, tightened at the target's first reading by the chord reach.

        Let $m_1$ be the first step at which the bound lets the target be read ($\bar a_i(m_1) > 0$).  Every
        feasible path either reads the target at $m_1$ or does not.  The tube $T_1, \dots, T_{m_1}$ of
        :mod:`rip_opt.informative.chord_reach` for ``S_i`` at ``m₁`` holds ``w(k)`` of every path of the first
        kind, so for those ``ā_j(k) ≤ a_j(dist(μ_j, S_j ∩ T_k))`` for ``k ≤ m₁`` and every object ``j``
        (case B); paths of the second kind have ``ā_i(m₁) = 0`` (case A).  Each case is a valid bound of
        its paths, so ``LB = min(LB_A, LB_B)`` and ``F_min = min(F_A, F_B)`` hold for all.  An empty tube
        proves case B impossible: then ``LB = LB_A``, and the next step is examined the same way.  Case A
        is split again up to ``splits`` times; at most ``max_tubes`` tubes of at most ``max_cells`` cells each
        are built, and, when ``max_seconds`` is given, within about that many seconds of wall clock (a tube cut
        short by the deadline is not used; the planner calls this only when the plain bound leaves a gap).
        Without ``max_seconds`` the budget is the counts alone, so the bound is the same on a loaded machine.
        ``base`` is :meth:`bound` for the same ``epsilon`` and ``max_depth`` when the caller has it already.
        The result is never below :meth:`bound`."""
        t0 = time.perf_counter()
        if (max_seconds is not None and not (math.isfinite(max_seconds) and max_seconds > 0)) or max_tubes < 0 \
                or splits < 0:
            raise PlanningError("tighten needs max_seconds > 0 (finite) or None, max_tubes >= 0 and splits >= 0, got "
                                f"{max_seconds}, {max_tubes}, {splits}")
        deadline = math.inf if max_seconds is None else t0 + max_seconds
        if base is None:
            base = self.bound(epsilon, max_depth=max_depth)
        if not base.finite or not (self.geodesic and self.domain.usable):
            return base
        budget = [max_tubes]
        found = self._split(epsilon, max_depth, None, base, splits, budget, cell, max_cells, deadline)
        if not found.value > base.value:
            return LowerBound(base.value, base.horizon, base.status, base.per_step, base.readings, base.reason,
                              time.perf_counter() - t0 + base.time, base.geodesic)
        used = max_tubes - budget[0]
        reason = found.reason + f" (tightened by the chord reach: {used} tube(s), {base.value:.6g} before)"
        return LowerBound(found.value, found.horizon, found.status, found.per_step, found.readings, reason,
                          time.perf_counter() - t0 + base.time, base.geodesic)

    def _coarse_to_fine(self, moves: int, cell: float, max_cells: int, deadline: float) -> ChordTube:
        """The target's tube at ``moves`` with cells of ``4 cell``, then ``2 cell``, then ``cell``: the first that
        is certified empty, else the finest that completed (coarse cells are cheaper, and just as valid).
        A finer level is tried only while ``T_m`` is smaller than four cells: a larger end set does not
        vanish when the cells shrink (the slack of a cell is at most its diameter of chord length); and only
        while four times this level's cells fit in ``max_cells`` (halving the side quadruples the cells of
        the same near zone: a finer tube that would run out of cells is given up, and its work is lost)."""
        best = ChordTube((), False, 0)
        for size in (4 * cell, 2 * cell, cell):
            started = time.perf_counter()
            tube = self.tube(self.viewpoints[self.target], moves, cell=size, max_cells=max_cells, deadline=deadline)
            if tube.certified_empty:
                return tube
            if not tube.complete:
                break
            best = tube
            # halving the cell quadruples the cells: skip the next level when that would run past the deadline
            # or past the cell budget (the finer tube would be given up, its work lost)
            now = time.perf_counter()
            if (tube.sets[-1].area >= 4 * size * size or now + 4 * (now - started) > deadline
                    or 4 * tube.cells > max_cells):
                break
        return best

    def _split(self, epsilon: float, max_depth: int | None, caps: np.ndarray | None, current: LowerBound,
               splits: int, budget: list[int], cell: float, max_cells: int, deadline: float) -> LowerBound:
        """One node of :meth:`tighten`'s case split: ``current`` (the bound under ``caps``), split at the
        target's first reading while ``splits`` and the tube ``budget`` last."""
        while current.finite and budget[0] > 0:
            col = current.readings[1:, self.target]
            first = np.flatnonzero(col > 0)
            if first.size == 0:
                return current
            m1 = int(first[0]) + 1
            budget[0] -= 1
            tube = self._coarse_to_fine(m1, cell, max_cells, deadline)
            if not tube.complete:
                return current
            without = _with_cap(caps, m1, self.n_obj, {(m1, self.target): 0.0})
            if tube.certified_empty:
                caps = without
                current = self.bound(epsilon, max_depth=max_depth, caps=caps)
                continue
            if splits <= 0:
                return current
            limits = {}
            for k, reach in enumerate(tube.sets, start=1):
                for j in range(self.n_obj):
                    seen = self.viewpoints[j].intersection(reach) if not self.viewpoints[j].is_empty else Polygon()
                    d = float(shapely.distance(Point(*self.means[j]), seen)) if not seen.is_empty else math.inf
                    if d > self.camera.sensing_range * (1 + 1e-9):
                        d = math.inf
                    limits[(k, j)] = float(self._reading(np.array([d]))[0])
            case_b = self.bound(epsilon, max_depth=max_depth, caps=_with_cap(caps, m1, self.n_obj, limits))
            case_a = self._split(epsilon, max_depth, without, self.bound(epsilon, max_depth=max_depth, caps=without),
                                 splits - 1, budget, cell, max_cells, deadline)
            low = case_a if case_a.value <= case_b.value else case_b
            horizons = [h for h in (case_a.horizon, case_b.horizon) if h is not None]
            horizon = min(horizons) if horizons else None
            reason = (f"every feasible path needs at least {horizon} moves" if horizon is not None else low.reason)
            if math.isfinite(low.value):
                status = low.status
            else:  # neither case has a feasible path: within the cap only, if either case says so
                capped_case = BoundStatus.HORIZON_CAP in (case_a.status, case_b.status)
                status = BoundStatus.HORIZON_CAP if capped_case else BoundStatus.INFEASIBLE
            return LowerBound(low.value, horizon, status, low.per_step, low.readings, reason, low.time, low.geodesic)
        return current

    # ------------------------------------------------------------------ bound
    def bound(self, epsilon: float, *, max_depth: int | None = None, caps: np.ndarray | None = None) -> LowerBound:
        """``LB``, ``F_min`` and ``L_k`` from the start (module docstring).

        ``caps`` ``(K, N)`` (optional) are further upper bounds on the readings ``ā_j(k)`` of the steps
        ``k < K`` (``inf`` for none): the bound then holds for the paths whose readings obey them (the case
        split of :meth:`tighten`)."""
        t0 = time.perf_counter()
        if not math.isfinite(epsilon) or epsilon <= 0:
            raise PlanningError(f"epsilon must be positive, got {epsilon}")
        if max_depth is not None and max_depth < 0:
            raise PlanningError(f"max_depth must be a non-negative number of moves (None: no cap), got {max_depth}")
        limit = np.zeros((0, self.n_obj)) if caps is None else np.asarray(caps, dtype=float)
        capped = int(limit.shape[0])
        chunk = 8
        k_max = max(0, capped - 1)
        raw = self.readings(k_max)
        while True:
            got = raw.copy()
            if capped:
                got[:capped] = np.minimum(got[:capped], limit)
            info = np.cumsum(got, axis=0)
            dets = _marginal_dets(self.omega0, info, self.target)
            hit = np.flatnonzero(dets <= epsilon)
            if hit.size:
                f = int(hit[0])
                return self._result(f, dets[:f + 1], got[:f + 1], max_depth, t0)
            if k_max >= self.saturation_step or k_max >= MAX_HORIZON:
                return self._tail(got, raw[-1], epsilon, max_depth, t0)
            upto = min(k_max + chunk, self.saturation_step)
            more = self._reading(self.step_distances(np.arange(k_max + 1, upto + 1)))
            raw = np.vstack([raw, more])
            k_max = upto
            chunk = min(2 * chunk, 256)

    def _tail(self, got: np.ndarray, rate: np.ndarray, epsilon: float, max_depth: int | None,
              t0: float) -> LowerBound:
        """Once the per-step readings are constant (``rate``, uncapped), ``Ā`` grows linearly: find ``F_min`` in
        closed form."""
        base = np.cumsum(got, axis=0)
        last = base[-1]
        k_last = got.shape[0] - 1
        # the limit of L_k: objects with rate > 0 become exactly known
        keep = np.repeat(rate <= 0, 2)
        ti = 2 * self.target
        if rate[self.target] > 0:
            limit = 0.0
        else:
            idx = np.flatnonzero(keep)
            sub = self.omega0[np.ix_(idx, idx)] + np.diag(np.repeat(last, 2)[idx])
            cov = np.linalg.inv(sub)
            pos = int(np.searchsorted(idx, ti))
            blk = cov[pos:pos + 2, pos:pos + 2]
            limit = float(blk[0, 0] * blk[1, 1] - blk[0, 1] * blk[1, 0])
        if limit >= epsilon:
            return LowerBound(math.inf, None, BoundStatus.INFEASIBLE, reason=(
                "no reachable position of the free space sees the target often enough: even with every "
                f"reachable reading the target's det Σ_i stays above {limit:.3g} > ε = {epsilon:.3g}"),
                time=time.perf_counter() - t0, geodesic=self.geodesic)
        lo, hi = k_last, k_last + 1
        while True:
            extra = np.array([hi - k_last], dtype=float)
            if _marginal_dets(self.omega0, last + extra[:, None] * rate, self.target)[0] <= epsilon:
                break
            lo, hi = hi, min(2 * hi, 10 * MAX_HORIZON)
            if lo >= 10 * MAX_HORIZON:
                break
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if _marginal_dets(self.omega0, last + (mid - k_last) * rate[None, :], self.target)[0] <= epsilon:
                hi = mid
            else:
                lo = mid
        f = min(hi, MAX_HORIZON)
        ks = np.arange(k_last + 1, f + 1, dtype=float)
        tail_info = last + (ks - k_last)[:, None] * rate
        info = np.vstack([base, tail_info])
        dets = _marginal_dets(self.omega0, info, self.target)
        readings = np.vstack([got, np.broadcast_to(rate, (ks.size, rate.size))])
        return self._result(f, dets, readings, max_depth, t0)

    def _result(self, f: int, dets: np.ndarray, readings: np.ndarray, max_depth: int | None,
                t0: float) -> LowerBound:
        value = float(np.sum(dets))
        status = BoundStatus.FINITE
        reason = f"every feasible path needs at least {f} moves"
        if max_depth is not None and f > max_depth:
            status = BoundStatus.HORIZON_CAP
            value = math.inf
            reason = f"every feasible path needs at least {f} moves, more than max_depth = {max_depth}"
        arr = np.array(dets, dtype=float)
        arr.setflags(write=False)
        return LowerBound(value, f, status, arr, np.array(readings), reason, time.perf_counter() - t0,
                          self.geodesic)

    # ------------------------------------------------------------------ cost-to-go
    def cost_to_go(self, positions: np.ndarray, covariances: np.ndarray, joint: bool, epsilon: float,
                   horizon: int = 64) -> np.ndarray:
        """A lower bound on the cost still to pay after the nodes at ``positions`` ``(n, 2)`` with covariances
        ``(n, d, d)`` (the target block, or the joint covariance when ``joint``), for those not yet localised.

        From a node at ``x`` the ``m``-th next reading of ``j`` is at distance ``≥ max(d*_j, ‖x − μ_j‖ − m δ)``
        (Euclidean reach, ``d*_j = dist(μ_j, S_j)``) and none is taken when ``‖x − μ_j‖ − m δ`` exceeds the
        range; with a joint covariance the other objects' future readings are dropped, which only lowers
        the bound: ``det Σ_i ≥ 1/det([Σ⁻¹]_ii + A_i I)`` (the marginal dominates the conditional).  The
        sum runs to the first ``m ≤ horizon`` with the bound ``≤ ε``.
        """
        x = np.asarray(positions, dtype=float).reshape(-1, 2)
        n = x.shape[0]
        if n == 0:
            return np.zeros(0)
        cov = np.asarray(covariances, dtype=float)
        if joint:
            sl = slice(2 * self.target, 2 * self.target + 2)
            omega = np.linalg.inv(cov)[:, sl, sl]
        else:
            a, b, c = cov[:, 0, 0], 0.5 * (cov[:, 0, 1] + cov[:, 1, 0]), cov[:, 1, 1]
            det = a * c - b * b
            omega = np.empty((n, 2, 2))
            omega[:, 0, 0], omega[:, 1, 1] = c / det, a / det
            omega[:, 0, 1] = omega[:, 1, 0] = -b / det
        tr = omega[:, 0, 0] + omega[:, 1, 1]
        dt = omega[:, 0, 0] * omega[:, 1, 1] - omega[:, 0, 1] * omega[:, 1, 0]
        mu = self.means[self.target]
        dist = np.hypot(*(x - mu).T)
        m = np.arange(1, horizon + 1, dtype=float)
        near = dist[:, None] - m[None, :] * self.step
        d = np.maximum(near, self.best_distance[self.target])
        reading = np.where(near <= self.camera.sensing_range,
                           1.0 / (self.camera.sigma0 + self.camera.kappa * np.where(np.isfinite(d), d, 0.0)) ** 2,
                           0.0)
        if not math.isfinite(self.best_distance[self.target]):
            reading[:] = 0.0
        info = np.cumsum(reading, axis=1)
        bound = 1.0 / (dt[:, None] + info * tr[:, None] + info * info)
        reached = bound <= epsilon
        upto = np.where(np.any(reached, axis=1), np.argmax(reached, axis=1), horizon - 1)
        mask = m[None, :] <= (upto[:, None] + 1)
        return np.sum(np.where(mask, bound, 0.0), axis=1)


def lower_bound(
    start: object,
    belief: Belief,
    object_id: str | int,
    *,
    workspace: Workspace,
    camera: Camera,
    robot_radius: float,
    object_radii: Mapping[str, float],
    step: float,
    epsilon: float,
    sensed_obstacles: Sequence[Obstacle] = (),
    objects_as_obstacles: bool = True,
    max_depth: int | None = None,
    max_vertices: int = MAX_VERTICES,
    cache: BoundCache | None = None,
    tighten: bool = False,
) -> LowerBound:
    """The certified lower bound ``LB ≤ J`` of every feasible path and the minimum horizon (module docstring).

    ``step`` is the longest move ``δ`` (the tree's ``max ‖u‖``, or the refinement's step limit); the
    other arguments are the planner's.  ``tighten`` applies :meth:`BoundModel.tighten` (the chord reach;
    up to a few seconds).  Raises :class:`PlanningError` for a start outside free space.
    """
    x0 = np.asarray(start, dtype=float).reshape(-1)[:2]
    target = belief.index(object_id)
    world = build_world(workspace, sensed_obstacles, float(robot_radius), belief,
                        {str(k): float(v) for k, v in object_radii.items()}, target, objects_as_obstacles)
    t0 = time.perf_counter()
    model = BoundModel(world, workspace.boundary_geometry, x0, belief, target, camera, step,
                       max_vertices=max_vertices, cache=cache)
    result = model.tighten(epsilon, max_depth=max_depth) if tighten else model.bound(epsilon, max_depth=max_depth)
    return LowerBound(result.value, result.horizon, result.status, result.per_step, result.readings,
                      result.reason, time.perf_counter() - t0, result.geodesic)
