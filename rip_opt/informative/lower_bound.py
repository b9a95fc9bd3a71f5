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
the component of ``x0`` in the workspace eroded by ``r`` minus the planning obstacles dilated by
polygons inscribed in their ``r``-neighbourhoods (round joins of 4 chords per quarter circle, vertices
on the circle of radius ``r (1 − 10⁻⁶)``: every chord lies inside the open ``r``-neighbourhood, so ``D``'s
obstacles lie inside ``F``'s blocked set; a finer polygon gives a smaller ``D``, hence a larger ``g``),
and ``g`` the geodesic distance in ``D`` (computed exactly on the visibility graph of ``x0`` and the
vertices of ``D``; with more than ``max_vertices`` vertices the obstacles are dropped and ``g`` is the
Euclidean distance, weaker but still valid).  A shortest path in
``D`` is a polyline through vertices of ``D``; its last node ``v`` sees ``w(m)`` within ``D``, so
``w(m) ∈ Vis(v) ∩ B(v, m δ − g(v))`` for some node ``v``.  ``Vis(v)`` is a superset of what ``v`` sees:
the points whose segment to ``v`` crosses none of the obstacles that do not touch ``v`` (only those
meeting the convex hull of ``v`` and the viewpoints can) and does not start into a convex obstacle
``v`` lies on (the open cone of its interior directions at ``v``).  ``w(m)`` also lies in the component
``F0`` of ``F`` that holds ``x0``, and a reading of ``j`` needs
``w(m) ∈ S_j = F0 ∩ B(μ_j, range) ∖ shadows(μ_j)`` (the polygons of
:mod:`rip_opt.informative.visibility` lie inside the true shadows, so ``S_j`` contains every viewpoint).
Hence

    a_j(w(m)) v_j(w(m)) ≤ ā_j(m) := a_j at the distance d_j(m) = min_v dist(μ_j, S_j ∩ Vis(v) ∩ B(v, m δ − g(v))),

(0 when every such set is empty; ``m = 0`` is evaluated exactly at ``x0``) and ``A_j(k) ≤ Ā_j(k) = Σ_{m ≤ k} ā_j(m)``.
Disks are polygons circumscribing the circles, so every set above only grows.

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
from rip_opt.informative.model import PlanningWorld, build_world
from rip_opt.informative.visibility import shadow_region
from rip_opt.world.shapes import Obstacle
from rip_opt.world.workspace import Workspace

#: Vertices of the polygon that circumscribes every disk of the bound.
_DISK_SIDES = 64
#: Above this many vertices of ``D`` the reach is Euclidean (module docstring).
MAX_VERTICES = 300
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
    """The bound of the module docstring.

    ``value`` = ``LB`` (``inf`` when infeasible), ``horizon`` = ``F_min`` (``None`` when infeasible),
    ``per_step`` = ``L_0..L_{F_min}``, ``readings`` ``(F_min+1, N)`` = the ``ā_j(m)`` used.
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


def _disk(center: np.ndarray, radius: float) -> Polygon:
    """A polygon that contains the closed disk ``B(center, radius)`` (circumscribed regular polygon)."""
    r = radius / math.cos(math.pi / _DISK_SIDES)
    t = 2.0 * math.pi * (np.arange(_DISK_SIDES) + 0.5) / _DISK_SIDES
    return Polygon(np.column_stack([center[0] + r * np.cos(t), center[1] + r * np.sin(t)]))


def _component(region: BaseGeometry, point: np.ndarray) -> BaseGeometry:
    p = Point(float(point[0]), float(point[1]))
    for part in getattr(region, "geoms", [region]):
        if part.covers(p):
            return part
    return Polygon()


def _vertices(geometry: BaseGeometry) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for part in getattr(geometry, "geoms", [geometry]):
        if isinstance(part, Polygon):
            out.append(np.asarray(part.exterior.coords)[:-1])
            out.extend(np.asarray(h.coords)[:-1] for h in part.interiors)
    return out


def _own_wedge(polygon: BaseGeometry, vertex: np.ndarray, reach: float) -> Polygon | None:
    """The points hidden from ``vertex`` by the convex ``polygon`` on whose boundary it lies: the open cone of
    the polygon's interior directions at ``vertex`` (between the two edges at a vertex, the open half-plane
    at a point inside an edge) — a segment from ``vertex`` into it enters the interior at once — as a fan
    ``reach`` deep whose points all lie in the cone.  ``None`` when the polygon is not convex or ``vertex``
    is not on its boundary (then nothing is removed, which only weakens the bound)."""
    if not isinstance(polygon, Polygon) or polygon.interiors or polygon.is_empty:
        return None
    if polygon.convex_hull.area > polygon.area * (1 + 1e-9):
        return None
    ring = np.asarray(polygon.exterior.coords)[:-1]
    gap = np.hypot(*(ring - vertex).T)
    k = int(np.argmin(gap))
    if gap[k] <= 1e-9:
        apex = ring[k]
        d1, d2 = ring[k - 1] - apex, ring[(k + 1) % ring.shape[0]] - apex
    else:
        a, b = ring, np.roll(ring, -1, axis=0)
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", vertex - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
        dist = np.hypot(*(a + t[:, None] * ab - vertex).T)
        e = int(np.argmin(dist))
        if dist[e] > 1e-9:
            return None
        apex = np.asarray(vertex, dtype=float)
        d1, d2 = a[e] - apex, b[e] - apex
    inside = np.asarray(polygon.centroid.coords[0]) - apex
    a1, a2, ac = (math.atan2(d[1], d[0]) for d in (d1, d2, inside))
    span = (a2 - a1) % (2 * math.pi)
    if (ac - a1) % (2 * math.pi) > span:  # the interior lies on the other side: go round the other way
        a1, span = a2, 2 * math.pi - span
    if span <= 1e-12 or span > math.pi + 1e-9:
        return None
    span = min(span, math.pi)
    angles = a1 + span * np.linspace(0.0, 1.0, 17)
    r = reach / math.cos(span / 32)
    fan = np.vstack([apex[None, :], apex + r * np.column_stack([np.cos(angles), np.sin(angles)])])
    return Polygon(fan)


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


class BoundModel:
    """The geometry of the bound for one planning world and belief (module docstring).

    ``start`` must lie in the free space; ``step`` is ``δ``.  Build once per planning call, then
    :meth:`bound` (from the start) and :meth:`cost_to_go` (from tree nodes).
    """

    def __init__(self, world: PlanningWorld, boundary: BaseGeometry, start: np.ndarray, belief: Belief,
                 target: int, camera: Camera, step: float, *, max_vertices: int = MAX_VERTICES) -> None:
        if not (math.isfinite(step) and step > 0):
            raise PlanningError(f"the bound needs a positive step, got {step}")
        self.camera = camera
        self.sight = world.sight
        self.step = float(step)
        self.target = target
        self.start = np.asarray(start, dtype=float).reshape(2)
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
        self.viewpoints: list[BaseGeometry] = []
        for j in range(self.n_obj):
            mu = self.means[j]
            if j not in wanted or self.free0.is_empty:
                self.viewpoints.append(Polygon())
                continue
            near = [g for g in obstacles if g.distance(Point(*mu)) <= camera.sensing_range]
            shadow = shadow_region(mu, near, camera.sensing_range / math.cos(math.pi / 6) + 1.0) if near else Polygon()
            if shadow is None:
                self.viewpoints.append(Polygon())
                continue
            s_j = self.free0.intersection(_disk(mu, camera.sensing_range))
            if not shadow.is_empty:
                s_j = s_j.difference(shadow)
            self.viewpoints.append(s_j)
        self.best_distance = np.array([float(shapely.distance(Point(*self.means[j]), s)) if not s.is_empty
                                       else math.inf for j, s in enumerate(self.viewpoints)])
        # the domain D ⊇ F of the geodesic distance: the boundary eroded by r and the planning obstacles dilated
        # by polygons inscribed in their r-disks (so D's obstacles lie inside F's blocked set)
        radius = world.tree_space.radius
        # each obstacle vertex becomes at most 5 vertices of D (quad_segs = 4: the inscribed arcs cut a corner by
        # r (1 − cos 11.25°) ≈ 0.02 r, against 0.08 r with quad_segs = 2); too many, and D is not built
        estimate = len(boundary.exterior.coords) + 5 * sum(len(v) for g in obstacles for v in _vertices(g))
        blockers: list[BaseGeometry] = []
        domain: BaseGeometry = Polygon()
        if obstacles and estimate <= max_vertices:
            inner = boundary.buffer(-radius) if radius > 0 else boundary
            # (shrunk by a hair so that no path of F can even touch them)
            grown = [g.buffer(radius * (1 - 1e-6), quad_segs=4) if radius > 0 else g for g in obstacles]
            merged = shapely.union_all(grown)
            domain = _component(inner.difference(merged) if not merged.is_empty else inner, self.start)
            blockers = [g for g in grown if not g.is_empty]
        # geodesic nodes: the start, then the vertices of D
        verts = _vertices(domain)
        nodes = np.vstack([self.start[None, :], *verts]) if verts else self.start[None, :]
        self.geodesic = nodes.shape[0] - 1 <= max_vertices and bool(blockers) and not domain.is_empty
        if not self.geodesic:
            nodes = self.start[None, :]
        self.nodes = nodes
        self.node_dist = self._geodesic(domain) if self.geodesic else np.zeros(1)
        # Vis(v) ∩ S_j for every node v of finite g; only the occluders that meet the hull of v and S_j can
        # block a segment from v to S_j
        self._sets: list[list[tuple[int, BaseGeometry, float, float]]] = []
        touching = [[k for k, g in enumerate(blockers) if g.distance(Point(*v)) <= 1e-9 * (1 + radius)]
                    for v in nodes] if self.geodesic else [[]]
        shapely.prepare(blockers)
        for j in range(self.n_obj):
            sets = []
            s_j = self.viewpoints[j]
            for k in range(nodes.shape[0]):
                if not math.isfinite(self.node_dist[k]) or s_j.is_empty:
                    continue
                v = nodes[k]
                s = s_j
                if self.geodesic:
                    far = float(np.max(np.hypot(*(np.asarray(shapely.get_coordinates(s)) - v).T)))
                    depth = far / math.cos(math.pi / 6) + 1.0
                    hull = shapely.convex_hull(shapely.union(s, Point(*v)))
                    near = np.flatnonzero(shapely.intersects(blockers, hull)).tolist() if blockers else []
                    others = [blockers[m] for m in near if m not in touching[k]]
                    parts = [shadow_region(v, others, depth)] if others else []
                    parts += [w for m in touching[k] if (w := _own_wedge(blockers[m], v, depth)) is not None]
                    parts = [q for q in parts if q is not None and not q.is_empty]
                    if parts:
                        s = s.difference(shapely.union_all(parts))
                if not s.is_empty:
                    far = float(np.max(np.hypot(*(np.asarray(shapely.get_coordinates(s)) - v).T)))
                    sets.append((k, s, far, float(shapely.distance(Point(*self.means[j]), s))))
            self._sets.append(sets)
        # from this many moves on every set is within reach: the readings no longer change
        fars = [self.node_dist[k] + far for sets in self._sets for k, _, far, _ in sets]
        self.saturation_step = math.ceil(max(fars) / self.step) + 1 if fars else 1
        self.limit_distance = np.array([min((d for _, _, _, d in sets), default=math.inf) for sets in self._sets])

    def _geodesic(self, domain: BaseGeometry) -> np.ndarray:
        """Shortest distances in ``D`` from the start to every node (visibility graph, Dijkstra)."""
        shapely.prepare(domain)
        n = self.nodes.shape[0]
        i, j = np.triu_indices(n, 1)
        a, b = self.nodes[i], self.nodes[j]
        same = np.all(np.abs(a - b) <= 1e-12, axis=1)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        ok = np.asarray(shapely.covers(domain, lines), dtype=bool) | same
        weight = np.full((n, n), math.inf)
        length = np.hypot(*(a - b).T)
        weight[i[ok], j[ok]] = length[ok]
        weight[j[ok], i[ok]] = length[ok]
        dist = np.full(n, math.inf)
        dist[0] = 0.0
        done = np.zeros(n, dtype=bool)
        for _ in range(n):
            cand = np.where(done, math.inf, dist)
            u = int(np.argmin(cand))
            if not math.isfinite(cand[u]):
                break
            done[u] = True
            dist = np.minimum(dist, dist[u] + weight[u])
        return dist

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
        m = np.asarray(steps, dtype=float)
        out = np.full((m.size, self.n_obj), math.inf)
        for j in range(self.n_obj):
            mu = Point(*self.means[j])
            for k, s, far, whole_distance in self._sets[j]:
                radius = m * self.step - self.node_dist[k]
                rows = np.flatnonzero(radius >= 0)
                if rows.size == 0:
                    continue
                d = np.full(rows.size, math.inf)
                whole = radius[rows] >= far
                d[whole] = whole_distance
                part = np.flatnonzero(~whole)
                if part.size:
                    # regular 64-gons of circumradius r / cos(π/64): they contain the disks of radius r
                    grow = radius[rows[part]] / math.cos(math.pi / _DISK_SIDES)
                    disks = shapely.buffer(shapely.points(np.broadcast_to(self.nodes[k], (part.size, 2))), grow,
                                           quad_segs=_DISK_SIDES // 4)
                    cut = shapely.intersection(s, disks)
                    d[part] = np.where(shapely.is_empty(cut), math.inf, shapely.distance(mu, cut))
                # both are lower bounds on the distance from μ_j to the exact set: keep the larger
                d = np.maximum(d, float(np.hypot(*(self.means[j] - self.nodes[k]))) - radius[rows])
                out[rows, j] = np.minimum(out[rows, j], d)
        return out

    def readings(self, k_max: int) -> np.ndarray:
        """``ā_j(m)`` for ``m = 0..k_max`` ``(k_max+1, N)``; row 0 is the exact reading at the start."""
        seen = self.camera.visibility(self.start[None, :], self.means, self.sight)[0]
        rows = [self._reading(np.where(seen, np.linalg.norm(self.means - self.start, axis=1), math.inf))]
        if k_max >= 1:
            rows.append(self._reading(self.step_distances(np.arange(1, k_max + 1))))
        return np.vstack(rows)

    # ------------------------------------------------------------------ bound
    def bound(self, epsilon: float, *, max_depth: int | None = None) -> LowerBound:
        """``LB``, ``F_min`` and ``L_k`` from the start (module docstring)."""
        t0 = time.perf_counter()
        if not math.isfinite(epsilon) or epsilon <= 0:
            raise PlanningError(f"epsilon must be positive, got {epsilon}")
        chunk = 8
        k_max = 0
        got = self.readings(0)
        while True:
            info = np.cumsum(got, axis=0)
            dets = _marginal_dets(self.omega0, info, self.target)
            hit = np.flatnonzero(dets <= epsilon)
            if hit.size:
                f = int(hit[0])
                return self._result(f, dets[:f + 1], got[:f + 1], max_depth, t0)
            if k_max >= self.saturation_step or k_max >= MAX_HORIZON:
                return self._tail(got, epsilon, max_depth, t0)
            upto = min(k_max + chunk, self.saturation_step)
            more = self._reading(self.step_distances(np.arange(k_max + 1, upto + 1)))
            got = np.vstack([got, more])
            k_max = upto
            chunk = min(2 * chunk, 256)

    def _tail(self, got: np.ndarray, epsilon: float, max_depth: int | None, t0: float) -> LowerBound:
        """Once the per-step readings are constant, ``Ā`` grows linearly: find ``F_min`` in closed form."""
        rate = got[-1]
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
) -> LowerBound:
    """The certified lower bound ``LB ≤ J`` of every feasible path and the minimum horizon (module docstring).

    ``step`` is the longest move ``δ`` (the tree's ``max ‖u‖``, or the refinement's step limit); the
    other arguments are the planner's.  Raises :class:`PlanningError` for a start outside free space.
    """
    x0 = np.asarray(start, dtype=float).reshape(-1)[:2]
    target = belief.index(object_id)
    world = build_world(workspace, sensed_obstacles, float(robot_radius), belief,
                        {str(k): float(v) for k, v in object_radii.items()}, target, objects_as_obstacles)
    if not bool(world.tree_space.contains(x0[None, :])[0]):
        raise PlanningError(f"start {x0.tolist()} is not in free space; the bound needs a free start")
    t0 = time.perf_counter()
    model = BoundModel(world, workspace.boundary_geometry, x0, belief, target, camera, step,
                       max_vertices=max_vertices)
    result = model.bound(epsilon, max_depth=max_depth)
    return LowerBound(result.value, result.horizon, result.status, result.per_step, result.readings,
                      result.reason, time.perf_counter() - t0, result.geodesic)
