"""The bound's domain geometry (:mod:`rip_opt.informative.lower_bound`, module docstring): the domain
``D`` of the geodesic distance with its visibility graph and hidden regions (:class:`BoundDomain`,
:func:`build_domain`, :class:`BoundCache`), the viewpoint sets ``S_j``, the graph nodes reached from a
start and the pieces of ``S_j`` each node sees.  Geometry only: no belief arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import PlanningError
from rip_opt.informative.chord_reach import convex_pieces, is_convex
from rip_opt.informative.visibility import shadow_region
from rip_opt.informative.visibility_graph import dijkstra, ring_neighbours, ring_vertices, visibility_weights

#: Vertices of the polygon that circumscribes every disk of the bound.
_DISK_SIDES = 64
#: Above this many vertices of ``D`` the reach is Euclidean (module docstring).
MAX_VERTICES = 300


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


def _own_wedge(polygon: BaseGeometry, vertex: np.ndarray, reach: float) -> Polygon | None:
    """The points hidden from ``vertex`` by the convex ``polygon`` on whose boundary it lies: the open cone of
    the polygon's interior directions at ``vertex`` (between the two edges at a vertex, the open half-plane
    at a point inside an edge) — a segment from ``vertex`` into it enters the interior at once — as a fan
    ``reach`` deep whose points all lie in the cone.  ``None`` when the polygon is not convex or ``vertex``
    is not on its boundary (then nothing is removed, which only weakens the bound)."""
    if not is_convex(polygon):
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




@dataclass(frozen=True, eq=False)
class BoundDomain:
    """The part of the bound's geometry that depends only on the workspace boundary, the planning
    obstacles and the robot radius (module docstring): the domain ``D`` (every component), its grown
    obstacles, the vertices of ``D`` with the visibility graph between them (``weight[a, b]`` = the
    length of ``[v_a, v_b]`` when ``D`` covers it, else ``inf``), and per vertex the region it cannot
    see (``hidden``: the shadows of the grown obstacles it does not touch and the wedges of those it
    lies on, deep enough to cover the workspace).  ``parts[c]`` is the vertex range of component ``c``.
    ``usable`` is false when ``D`` was not built (no obstacles, or more than ``max_vertices``)."""

    domain: BaseGeometry
    blockers: tuple[BaseGeometry, ...]
    vertices: np.ndarray
    weight: np.ndarray
    hidden: np.ndarray
    parts: tuple[tuple[BaseGeometry, int, int], ...]
    depth: float
    usable: bool
    convex: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    radius: float = 0.0
    #: per blocker, convex polygons inside it whose union it is (empty for a convex one): each casts its shadow
    pieces: tuple[tuple[BaseGeometry, ...], ...] = ()

    def hidden_at(self, indices: np.ndarray) -> np.ndarray:
        """``hidden`` of the vertices ``indices``, computed on first use and kept (the memo is this object's)."""
        for k in np.asarray(indices, dtype=int):
            if self.hidden[k] is None:
                self.hidden[k] = _hidden_from(self.vertices[k], self.blockers, self.convex, self.depth, self.radius,
                                              self.pieces)
        return self.hidden[np.asarray(indices, dtype=int)]


def _hidden_from(point: np.ndarray, blockers: Sequence[BaseGeometry], convex: np.ndarray, depth: float,
                 radius: float, pieces: Sequence[Sequence[BaseGeometry]] = ()) -> BaseGeometry:
    """A subset of the points whose segment to ``point`` leaves ``D`` (module docstring, ``Vis(v)``): the
    shadows of the blockers ``point`` does not touch, and the open wedges of the convex ones it lies on.

    The shadow of a convex blocker ``O`` at distance ``ρ > 0`` from ``v`` is the convex set
    ``{v + t (o − v) : o ∈ O, t ≥ 1}``; the convex hull of ``O`` and ``v + T (O − v)``, ``T = depth / ρ``,
    lies inside it and holds every point of it within ``depth`` of ``v``.  A non-convex blocker with convex
    ``pieces`` (their union) casts the union of the pieces' shadows, which is its own shadow: a segment meets
    the blocker exactly when it meets one of them.  Other blockers (not convex and not split, or nearer than
    10⁻⁶) go through :func:`rip_opt.informative.visibility.shadow_region`."""
    if not blockers:
        return Polygon()
    gap = np.asarray(shapely.distance(np.asarray(blockers, dtype=object), Point(*point)), dtype=float)
    touching = gap <= 1e-9 * (1 + radius)
    split = np.array([k < len(pieces) and len(pieces[k]) > 0 for k in range(len(blockers))], dtype=bool)
    fast = (convex | split) & ~touching & (gap > 1e-6)
    rings: list[tuple[np.ndarray, float]] = []
    for m in np.flatnonzero(fast & convex).tolist():
        rings.append((np.asarray(blockers[m].exterior.coords)[:-1], float(gap[m])))
    for m in np.flatnonzero(fast & ~convex).tolist():
        parts_m = np.asarray(pieces[m], dtype=object)
        gaps = np.asarray(shapely.distance(parts_m, Point(*point)), dtype=float)  # ≥ gap[m] > 10⁻⁶
        rings.extend((np.asarray(q.exterior.coords)[:-1], float(d)) for q, d in zip(parts_m, gaps, strict=True))
    parts: list[BaseGeometry] = []
    for ring, rho in rings:
        scale = depth / rho
        parts.append(shapely.convex_hull(shapely.multipoints(np.vstack([ring, point + scale * (ring - point)]))))
    slow = [blockers[m] for m in np.flatnonzero(~fast & ~touching).tolist()]
    if slow:
        parts.append(shadow_region(point, slow, depth))
    parts += [w for m in np.flatnonzero(touching).tolist() if (w := _own_wedge(blockers[m], point, depth)) is not None]
    parts = [q for q in parts if q is not None and not q.is_empty]
    return shapely.union_all(parts) if parts else Polygon()


def build_domain(boundary: BaseGeometry, obstacles: Sequence[BaseGeometry], radius: float,
                 max_vertices: int = MAX_VERTICES) -> BoundDomain:
    """The :class:`BoundDomain` of a workspace (independent of the start, the belief, the camera, the step)."""
    obstacles = [g for g in obstacles if not g.is_empty]
    x0, y0, x1, y1 = boundary.bounds
    depth = math.hypot(x1 - x0, y1 - y0) / math.cos(math.pi / 6) + 1.0
    # each obstacle vertex becomes at most 5 vertices of D (quad_segs = 4: the inscribed arcs cut a corner by
    # r (1 − cos 11.25°) ≈ 0.02 r, against 0.08 r with quad_segs = 2); too many, and D is not built
    estimate = len(boundary.exterior.coords) + 5 * sum(len(v) for g in obstacles for v in ring_vertices(g))
    empty = BoundDomain(Polygon(), (), np.zeros((0, 2)), np.zeros((0, 0)), np.zeros(0, dtype=object), (), depth,
                        False)
    if not obstacles or estimate > max_vertices:
        return empty
    inner = boundary.buffer(-radius) if radius > 0 else boundary
    # (shrunk by a hair so that no path of F can even touch them)
    grown = [g.buffer(radius * (1 - 1e-6), quad_segs=4) if radius > 0 else g for g in obstacles]
    merged = shapely.union_all(grown)
    domain = inner.difference(merged) if not merged.is_empty else inner
    blockers = tuple(g for g in grown if not g.is_empty)
    parts: list[tuple[BaseGeometry, int, int]] = []
    verts: list[np.ndarray] = []
    count = 0
    for part in getattr(domain, "geoms", [domain]):
        if not isinstance(part, Polygon) or part.is_empty:
            continue
        vs = ring_vertices(part)
        n = sum(v.shape[0] for v in vs)
        parts.append((part, count, count + n))
        verts.extend(vs)
        count += n
    if count == 0 or count > max_vertices:
        return empty
    nodes = np.vstack(verts)
    # the ring neighbours of every vertex: a shortest path leaves a vertex only along a line that supports D's
    # boundary there (both neighbours on one side), so the other edges out of it are never needed
    weight = visibility_weights(domain, nodes, nodes, ring_neighbours(verts))
    convex = np.array([is_convex(g) for g in blockers], dtype=bool)
    pieces = tuple(() if c else tuple(convex_pieces(g)) for g, c in zip(blockers, convex, strict=True))
    return BoundDomain(domain, blockers, nodes, weight, np.full(count, None, dtype=object), tuple(parts), depth,
                       True, convex, float(radius), pieces)


class BoundCache:
    """The :class:`BoundDomain` of recent workspaces, for reuse across bounds (every plan of a mission, every
    node of a study): the domain ``D``, its visibility graph and what each vertex sees depend only on the
    boundary, the planning obstacles, the radius and ``max_vertices``, so a bound started elsewhere, with
    another belief, camera or step, reuses them.  Keyed by the exact geometry (WKB); keeps the
    ``max_entries`` most recently used.  An explicit object: whoever builds bounds owns one."""

    def __init__(self, max_entries: int = 4) -> None:
        if max_entries < 1:
            raise PlanningError(f"a bound cache needs max_entries >= 1, got {max_entries}")
        self.max_entries = int(max_entries)
        self._entries: dict[tuple[object, ...], BoundDomain] = {}
        self.hits = 0
        self.misses = 0

    def domain(self, boundary: BaseGeometry, obstacles: Sequence[BaseGeometry], radius: float,
               max_vertices: int = MAX_VERTICES) -> BoundDomain:
        key = (shapely.to_wkb(boundary), tuple(shapely.to_wkb(g) for g in obstacles if not g.is_empty),
               float(radius), int(max_vertices))
        found = self._entries.pop(key, None)
        if found is None:
            self.misses += 1
            found = build_domain(boundary, obstacles, radius, max_vertices)
            while len(self._entries) >= self.max_entries:
                self._entries.pop(next(iter(self._entries)))
        else:
            self.hits += 1
        self._entries[key] = found
        return found


def viewpoint_sets(free0: BaseGeometry, obstacles: Sequence[BaseGeometry], means: np.ndarray, wanted: set[int],
                   sensing_range: float) -> list[BaseGeometry]:
    """The viewpoint sets ``S_j``: the points of the start's free component ``free0`` within sensing range
    of ``μ_j`` and outside the shadow its nearby obstacles cast (empty for objects not in ``wanted``)."""
    viewpoints: list[BaseGeometry] = []
    for j in range(means.shape[0]):
        mu = means[j]
        if j not in wanted or free0.is_empty:
            viewpoints.append(Polygon())
            continue
        near = [g for g in obstacles if g.distance(Point(*mu)) <= sensing_range]
        shadow = shadow_region(mu, near, sensing_range / math.cos(math.pi / 6) + 1.0) if near else Polygon()
        if shadow is None:
            viewpoints.append(Polygon())
            continue
        s_j = free0.intersection(_disk(mu, sensing_range))
        if not shadow.is_empty:
            s_j = s_j.difference(shadow)
        viewpoints.append(s_j)
    return viewpoints


@dataclass(frozen=True, eq=False)
class GeodesicNodes:
    """The start and the vertices of its part of ``D`` with their geodesic distances from the start
    (``node_dist``, ``inf`` out of reach) and per node the region it cannot see (``hidden``);
    ``geodesic`` is False when ``D`` is not usable or does not hold the start (then the start alone)."""

    geodesic: bool
    nodes: np.ndarray
    node_dist: np.ndarray
    hidden: np.ndarray


def geodesic_nodes(dom: BoundDomain, start: np.ndarray, radius: float) -> GeodesicNodes:
    """The graph nodes of the bound from ``start`` in the domain ``dom`` (robot radius ``radius``)."""
    start_point = Point(*start)
    part = next(((lo, hi) for g, lo, hi in dom.parts if g.covers(start_point)), None) if dom.usable else None
    if part is None:
        return GeodesicNodes(False, start[None, :], np.zeros(1), np.array([Polygon()], dtype=object))
    lo, hi = part
    verts = dom.vertices[lo:hi]
    nodes = np.vstack([start[None, :], verts])
    weight = np.full((nodes.shape[0], nodes.shape[0]), math.inf)
    weight[1:, 1:] = dom.weight[lo:hi, lo:hi]
    first = visibility_weights(dom.domain, start[None, :], verts)[0]
    weight[0, 1:] = weight[1:, 0] = first
    weight[0, 0] = 0.0
    hidden = np.empty(nodes.shape[0], dtype=object)
    initial = np.full(nodes.shape[0], math.inf)
    initial[0] = 0.0
    node_dist = dijkstra(weight, initial)[0]
    hidden[0] = _hidden_from(start, dom.blockers, dom.convex, dom.depth, radius, dom.pieces)
    finite = np.flatnonzero(np.isfinite(node_dist[1:]))
    hidden[1 + finite] = dom.hidden_at(lo + finite)
    return GeodesicNodes(True, nodes, node_dist, hidden)


def visible_pieces(viewpoints: Sequence[BaseGeometry], graph: GeodesicNodes,
                   means: np.ndarray) -> list[list[tuple[int, BaseGeometry, float, float]]]:
    """Per object ``j``, ``Vis(v) ∩ S_j`` for every node ``v`` of finite distance, as ``(node, piece,
    farthest point of the piece from v, distance from μ_j to the piece)`` (the hidden regions cover
    the whole workspace)."""
    out: list[list[tuple[int, BaseGeometry, float, float]]] = []
    reach = np.flatnonzero(np.isfinite(graph.node_dist))
    for j, s_j in enumerate(viewpoints):
        sets: list[tuple[int, BaseGeometry, float, float]] = []
        if not s_j.is_empty and reach.size:
            cut = np.asarray(shapely.difference(s_j, graph.hidden[reach]), dtype=object)
            keep = ~np.asarray(shapely.is_empty(cut), dtype=bool)
            kept, geoms = reach[keep], cut[keep]
            if kept.size:
                coords, index = shapely.get_coordinates(geoms, return_index=True)
                gap = np.hypot(*(coords - graph.nodes[kept][index]).T)
                far = np.full(kept.size, -math.inf)
                np.maximum.at(far, index, gap)
                near_mu = np.asarray(shapely.distance(Point(*means[j]), geoms), dtype=float)
                sets = [(int(k), g, float(f), float(d)) for k, g, f, d in
                        zip(kept, geoms, far, near_mu, strict=True)]
        out.append(sets)
    return out
