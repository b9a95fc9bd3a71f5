"""Geodesic seed paths for the informative tree (issue 18): the quickest ways into the target's view.

Out of the camera's view every term of ``J = Σ_k det Σ_i(k+1)`` is the prior's ``det Σ_i(0)`` (or the
value the other objects' readings leave), so ``J`` is set mostly by the number of moves before the first
reading of the target.  A lattice of fixed-length headings reaches a viewpoint behind a wall gap later
than a path that hugs the wall ends; these seeds supply such paths, and the tree grows on from them
(:meth:`rip_opt.informative.search.TreeSearch.graft`).

Construction, on the tree's free space ``F`` (the robot's disk clear of the planning obstacles and the
object disks):

1. **Domain.**  ``P`` = ``F`` eroded by a margin (:class:`InsetSpace`), simplified with tolerance ``τ``
   and eroded by ``2τ`` more (mitred joins, so no new vertices): ``P ⊆ F`` up to the simplification,
   with few vertices.  Seeds are built with a comfortable margin first (paths the controller follows
   at speed) and, when those do not close the gap, with a margin of half a millimetre.
2. **Visibility graph** on the vertices of ``P`` (:mod:`rip_opt.informative.visibility_graph`, the
   reduced graph: an edge wherever the segment lies in ``P`` and supports ``P`` at its start); Dijkstra
   gives the geodesic distance in ``P`` from a point to every vertex, and the shortest polyline from a
   point to any goal seen by some vertex (or by the point itself).
3. **Goals.**  ``V`` = ``P`` ∩ the sensing disk of ``μ_i`` minus the shadows of the planning obstacles
   (:func:`rip_opt.informative.visibility.shadow_region`); ``x̂`` = the point of ``V`` nearest to
   ``μ_i`` (the best reading); ``e_1, e_2, …`` = points of ``∂V`` in increasing geodesic distance from
   the start (the earliest entries into the view).  Seed polylines: start → ``x̂``, and start → ``e_k``
   → ``x̂`` for the nearest entries; with a correlated prior (the other objects' readings inform the
   target) also start → (an entry into another object's view) → ``x̂``.
4. **Pursuit.**  A polyline becomes waypoints with moves ``≤ δ`` (:func:`pursue`): each move goes to the
   free candidate point within ``δ`` that leaves the least polyline length ``h`` still to go (measured
   from the candidate through the next polyline vertex it sees in ``F``), so moves cut or swing wide of
   the polyline's corners instead of stopping at them; :func:`tighten` then pulls every waypoint forward
   (pattern search on ``Σ_k h(w(k))``, moves kept ``≤ δ`` and free).  A seed ends at ``x̂``; the tree's
   grafting adds "stay" readings there until the exact model localises the target.

Every seed is only a candidate: the tree computes its nodes with the exact Riccati map, its moves are
checked again there, and nothing here is needed for any certificate (the bound is independent).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import shapely
from shapely.geometry import Point
from shapely.geometry.base import BaseGeometry

from rip_opt.informative.visibility import shadow_region
from rip_opt.informative.visibility_graph import (
    dijkstra,
    ring_neighbours,
    ring_vertices,
    supports_at,
    visibility_weights,
)
from rip_opt.world.workspace import FreeSpace

logger = logging.getLogger(__name__)

#: Simplification tolerance ``τ`` (m) of the domain ``P``.
TOLERANCE = 0.004
#: Distance (m) the seeds keep inside the free space's boundary (:class:`InsetSpace`).
SEED_MARGIN = 0.0005
#: The seeds' clearance (m) tried first (:class:`InsetSpace`): paths that keep off the walls.
COMFORT_MARGIN = 0.1
#: Inset (m) of the goal region ``V`` inside ``P``.
INSET = 5e-4
#: Points sampled on ``∂V`` as entry candidates.
ENTRY_SAMPLES = 48
#: Candidates of one pursuit move checked per batch.
CHUNK = 16
#: Largest number of vertices of ``P`` for which the visibility graph is built.
MAX_VERTICES = 400


class SegmentTest(Protocol):
    """What the pursuit needs of a free space: :meth:`rip_opt.world.workspace.FreeSpace.segments_free`."""

    def segments_free(self, starts: object, ends: object) -> np.ndarray: ...


class InsetSpace:
    """The free space ``F`` eroded by ``margin`` (mitred joins): where the seeds are built.

    The seeds hug the wall ends, so they run along the boundary of the space they are built in.  A
    ``margin`` of :data:`SEED_MARGIN` leaves room for the polygonal disks ``F`` is built from (a 64-gon
    inside a circle of radius ``ρ`` reaches ``ρ cos(π/64)``, 0.12 % short of it); the larger
    :data:`COMFORT_MARGIN` gives paths the reactive controller follows at speed (it slows down next to
    obstacles).  The tree checks every grafted move against ``F`` itself.
    """

    def __init__(self, free_space: FreeSpace, margin: float = SEED_MARGIN) -> None:
        self.region = free_space.region.buffer(-margin, join_style="mitre", mitre_limit=10.0)
        shapely.prepare(self.region)

    def segments_free(self, starts: object, ends: object) -> np.ndarray:
        a: np.ndarray = np.asarray(starts, dtype=float).reshape(-1, 2)
        b = np.asarray(ends, dtype=float).reshape(-1, 2)
        if a.shape[0] == 1 and b.shape[0] > 1:
            a = np.repeat(a, b.shape[0], axis=0)
        lines = _lines(a, b)
        same = np.all(a == b, axis=1)
        if np.any(same):
            lines[same] = shapely.points(a[same])
        return np.asarray(shapely.covers(self.region, lines), dtype=bool)


def _lines(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return shapely.linestrings(np.stack([a, b], axis=1))


class VisibilityGraph:
    """Shortest paths in the polygon ``P`` of the module docstring (steps 1–2)."""

    def __init__(self, region: BaseGeometry, tolerance: float = TOLERANCE) -> None:
        domain = region.simplify(tolerance).buffer(-2.0 * tolerance, join_style="mitre", mitre_limit=10.0)
        self.domain: BaseGeometry = domain
        shapely.prepare(domain)
        rings = ring_vertices(domain)
        self.vertices = np.vstack(rings) if rings else np.zeros((0, 2))
        n = self.vertices.shape[0]
        self.usable = 0 < n <= MAX_VERTICES
        self._seen: dict[tuple[bytes, bool], np.ndarray] = {}
        self._trees: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self._neighbours = ring_neighbours(rings)
        # the reduced visibility graph: the same shortest paths as the full one (visibility_graph module)
        self.weight = (visibility_weights(domain, self.vertices, self.vertices, self._neighbours)
                       if self.usable else np.full((n, n), math.inf))

    def contains(self, points: np.ndarray) -> np.ndarray:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.asarray(shapely.intersects_xy(self.domain, p[:, 0], p[:, 1]), dtype=bool)

    def _sees(self, points: np.ndarray, supporting: bool = False) -> np.ndarray:
        """``(n_vertices, len(points))``: the segment from each vertex to each point lies in ``P`` (memoised).

        ``supporting``: only segments whose line supports ``P``'s boundary at the vertex (both ring
        neighbours on one side, :func:`~rip_opt.informative.visibility_graph.visibility_weights`' test) are
        tested, the others count as unseen.  The last vertex of a shortest path to a point is such a
        vertex (a taut path wraps round it; a segment entering the corner could be cut short), so the
        shortest routes of :meth:`routes` are the same with far fewer segments tested."""
        key = (np.ascontiguousarray(points, dtype=float).tobytes(), supporting)
        hit = self._seen.get(key)
        if hit is not None:
            return hit
        n, m = self.vertices.shape[0], points.shape[0]
        a = np.repeat(self.vertices, m, axis=0)
        b = np.tile(points, (n, 1))
        if supporting:
            prev, nxt = self._neighbours
            test = supports_at(a, b, np.repeat(prev, m, axis=0), np.repeat(nxt, m, axis=0))
            flat = np.zeros(n * m, dtype=bool)
            if np.any(test):
                flat[test] = np.asarray(shapely.covers(self.domain, _lines(a[test], b[test])), dtype=bool)
            out = flat.reshape(n, m)
        else:
            out = np.asarray(shapely.covers(self.domain, _lines(a, b)), dtype=bool).reshape(n, m)
        self._seen[key] = out
        return out

    def tree_from(self, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Dijkstra from ``source``: the geodesic distance to every vertex and its predecessor (−1: the source)."""
        key = np.ascontiguousarray(source, dtype=float).tobytes()
        hit = self._trees.get(key)
        if hit is not None:
            return hit
        seen = self._sees(source[None, :])[:, 0]
        dist, pred = dijkstra(self.weight, np.where(seen, np.hypot(*(self.vertices - source).T), math.inf))
        self._trees[key] = (dist, pred)
        return dist, pred

    def routes(self, source: np.ndarray, goals: np.ndarray) -> tuple[list[np.ndarray | None], np.ndarray]:
        """The shortest polyline in ``P`` from ``source`` to each goal (None when none) and its length."""
        dist, pred = self.tree_from(source)
        seen = self._sees(goals, supporting=True)
        direct = np.asarray(shapely.covers(self.domain, _lines(np.broadcast_to(source, goals.shape), goals)),
                            dtype=bool)
        out: list[np.ndarray | None] = []
        lengths = np.full(goals.shape[0], math.inf)
        for g in range(goals.shape[0]):
            via = np.where(seen[:, g], dist + np.hypot(*(self.vertices - goals[g]).T), math.inf)
            best = int(np.argmin(via)) if via.size else -1
            straight = float(np.hypot(*(goals[g] - source))) if direct[g] else math.inf
            if math.isfinite(straight) and straight <= (via[best] if best >= 0 else math.inf):
                out.append(np.array([source, goals[g]]))
                lengths[g] = straight
                continue
            if best < 0 or not math.isfinite(via[best]):
                out.append(None)
                continue
            chain = [goals[g]]
            u = best
            while u >= 0:
                chain.append(self.vertices[u])
                u = int(pred[u])
            chain.append(source)
            out.append(np.array(chain[::-1]))
            lengths[g] = via[best]
        return out, lengths


def pursue(polyline: np.ndarray, free_space: SegmentTest, step: float, *, directions: int = 48,
           lookahead: int = 4, max_moves: int = 400) -> np.ndarray | None:
    """Waypoints that follow ``polyline`` with moves ``≤ step`` and free segments (module docstring, step 4).

    With ``R_j`` the length of the polyline from its vertex ``v_j`` to its end, a point ``p`` is at
    ``h(p) = min_j ‖p − v_j‖ + R_j`` over the next ``lookahead`` vertices whose segment from ``p`` is free;
    each move goes to the candidate (``directions`` headings × lengths ``δ, 0.8δ, 0.6δ``, and a move of
    ``min(δ, distance)`` straight at each vertex ahead; free segment) of least ``h`` — so a move may cut
    a corner of the polyline or swing wide of it, where a walk along the polyline would stop at the
    corner.  The candidates are checked in increasing order of ``h`` without the line-of-sight test (a
    lower bound on ``h``), :data:`CHUNK` at a time, until none left can win.  Finally :func:`tighten`
    pulls the waypoints forward.  The last move lands on the polyline's end.  Returns the
    waypoints ``(n, 2)`` from ``polyline[0]``, or None when no candidate lowers ``h`` or more than
    ``max_moves`` moves would be needed.
    """
    poly = np.asarray(polyline, dtype=float).reshape(-1, 2)
    keep = np.concatenate([[True], np.hypot(*np.diff(poly, axis=0).T) > 1e-12])
    poly = poly[keep]
    goal = poly[-1]
    tail = np.concatenate([np.cumsum(np.hypot(*np.diff(poly, axis=0).T)[::-1])[::-1], [0.0]])
    angles = 2.0 * np.pi * np.arange(directions) / directions
    heads = np.column_stack([np.cos(angles), np.sin(angles)])
    moves = np.vstack([f * step * heads for f in (1.0, 0.8, 0.6)])
    here, level, ahead = poly[0], float(tail[0]), 1
    points = [here]
    while ahead < poly.shape[0]:
        if len(points) > max_moves:
            return None
        if float(np.hypot(*(goal - here))) <= step * (1.0 + 1e-12) and bool(
                free_space.segments_free(here[None, :], goal[None, :])[0]):
            points.append(goal)
            break
        idx = np.arange(ahead, min(poly.shape[0], ahead + lookahead))
        # the sampled headings, and a full move straight at each vertex ahead
        toward = poly[idx] - here
        reach = np.hypot(*toward.T)
        direct = here + toward * (np.minimum(step, reach) / np.where(reach > 0, reach, 1.0))[:, None]
        cand = np.vstack([direct[reach > 0], here + moves])
        # h ≥ the same sum without the line-of-sight test (h_opt): candidates are checked in increasing h_opt,
        # a chunk at a time, until no unchecked one can beat the best found (the result of checking them all)
        gap = cand[:, None, :] - poly[idx][None, :, :]
        h_opt = np.min(np.hypot(gap[..., 0], gap[..., 1]) + tail[idx][None, :], axis=1)
        order = np.argsort(h_opt, kind="stable")
        best, k, vertex = math.inf, -1, ahead
        for lo in range(0, order.size, CHUNK):
            if h_opt[order[lo]] >= best:
                break
            rows = order[lo:lo + CHUNK]
            rows = rows[free_space.segments_free(np.broadcast_to(here, cand[rows].shape), cand[rows])]
            if rows.size == 0:
                continue
            a = np.repeat(cand[rows], idx.size, axis=0)
            b = np.tile(poly[idx], (rows.size, 1))
            seen = free_space.segments_free(a, b).reshape(rows.size, idx.size)
            cost = np.where(seen, np.hypot(*(a - b).T).reshape(rows.size, idx.size) + tail[idx][None, :], math.inf)
            j = int(np.argmin(np.min(cost, axis=1)))
            if float(np.min(cost[j])) < best:
                best, k, vertex = float(np.min(cost[j])), int(rows[j]), int(idx[int(np.argmin(cost[j]))])
        if k < 0 or not best < level - 1e-9:
            return None
        here, level, ahead = cand[k], best, vertex
        if level <= 1e-12 * step:
            points.append(goal)
            break
        points.append(here)
    return tighten(np.array(points), poly, free_space, step, lookahead=lookahead)


def _remaining(points: np.ndarray, poly: np.ndarray, tail: np.ndarray, free_space: SegmentTest,
               lookahead: int, ahead: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``h`` of :func:`pursue` at each point (vertices ``ahead[k] …`` of the polyline) and the vertex used."""
    n = poly.shape[0]
    idx = np.minimum(ahead[:, None] + np.arange(lookahead)[None, :], n - 1)
    a = np.repeat(points, lookahead, axis=0)
    b = poly[idx.reshape(-1)]
    same = np.all(a == b, axis=1)
    seen = np.ones(a.shape[0], dtype=bool)
    if np.any(~same):
        seen[~same] = free_space.segments_free(a[~same], b[~same])
    cost = np.where(seen, np.hypot(*(a - b).T) + tail[idx.reshape(-1)], math.inf).reshape(-1, lookahead)
    k = np.argmin(cost, axis=1)
    return cost[np.arange(cost.shape[0]), k], idx[np.arange(idx.shape[0]), k]


def tighten(points: np.ndarray, polyline: np.ndarray, free_space: SegmentTest, step: float, *,
            lookahead: int = 4, radii: tuple[float, ...] = (0.04, 0.01, 0.0025),
            directions: int = 8, sweeps: int = 3) -> np.ndarray:
    """Pull the waypoints of a pursuit forward: pattern search on ``Σ_k h(w(k))`` (``h`` of :func:`pursue`).

    Each interior waypoint ``w(k)`` (the first and last stay) moves by ``r (cos θ, sin θ)`` when that
    lowers ``h(w(k))`` and keeps both adjacent moves ``≤ step`` and free; ``r`` runs over ``radii``.
    Lowering ``h`` of every waypoint is what lets a later waypoint enter a view one move earlier
    (a greedy pursuit stops short at corners).  The result keeps the rules by construction.
    """
    w = np.array(points, dtype=float)
    poly = np.asarray(polyline, dtype=float)
    if w.shape[0] < 3:
        return w
    tail = np.concatenate([np.cumsum(np.hypot(*np.diff(poly, axis=0).T)[::-1])[::-1], [0.0]])
    ahead = np.ones(w.shape[0], dtype=np.int64)
    level, used = _remaining(w, poly, tail, free_space, lookahead, ahead)
    ahead = np.maximum(used, 1)
    angles = 2.0 * np.pi * np.arange(directions) / directions
    heads = np.column_stack([np.cos(angles), np.sin(angles)])
    limit = step
    m = heads.shape[0]
    for r in radii:
        for _ in range(sweeps):
            moved = False
            # the odd, then the even interior waypoints at once: their neighbours stay fixed meanwhile
            for parity in (1, 0):
                ks = np.arange(1, w.shape[0] - 1)
                ks = ks[ks % 2 == parity]
                if ks.size == 0:
                    continue
                cand = (w[ks][:, None, :] + r * heads[None, :, :]).reshape(-1, 2)
                prev = np.repeat(w[ks - 1], m, axis=0)
                nxt = np.repeat(w[ks + 1], m, axis=0)
                ok = (np.hypot(*(cand - prev).T) <= limit) & (np.hypot(*(nxt - cand).T) <= limit)
                rows = np.flatnonzero(ok)
                if rows.size:
                    free = free_space.segments_free(prev[rows], cand[rows])
                    free &= free_space.segments_free(cand[rows], nxt[rows])
                    ok[rows] = free
                rows = np.flatnonzero(ok)
                if rows.size == 0:
                    continue
                owner = ks[rows // m]
                h_all = np.full(cand.shape[0], math.inf)
                v_all = np.zeros(cand.shape[0], dtype=np.int64)
                h_all[rows], v_all[rows] = _remaining(cand[rows], poly, tail, free_space, lookahead,
                                                      np.maximum(1, ahead[owner] - 1))
                h_all = h_all.reshape(ks.size, m)
                pick = np.argmin(h_all, axis=1)
                best = h_all[np.arange(ks.size), pick]
                better = best < level[ks] - 1e-12
                if np.any(better):
                    kk = ks[better]
                    flat = np.flatnonzero(better) * m + pick[better]
                    w[kk] = cand[flat]
                    level[kk] = best[better]
                    ahead[kk] = np.maximum(1, v_all[flat])
                    moved = True
            if not moved:
                break
    return w


@dataclass(frozen=True)
class SeedOptions:
    """How many seeds: the entry points tried into the target's view (``entries``) and into each other
    object's view (``other_entries``), and the longest seed (``max_moves``)."""

    entries: int = 4
    other_entries: int = 2
    max_moves: int = 60


def view_region(graph: VisibilityGraph, mean: np.ndarray, sensing_range: float,
                obstacles: Sequence[BaseGeometry]) -> BaseGeometry:
    """``V``: the points of ``P`` within range of ``mean`` outside the obstacles' shadows (module docstring)."""
    mu = np.asarray(mean, dtype=float).reshape(2)
    view = graph.domain.intersection(Point(*mu).buffer(sensing_range * (1.0 - 1e-6), quad_segs=32))
    near = [g for g in obstacles if not g.is_empty and g.distance(Point(*mu)) <= sensing_range]
    if near:
        shadow = shadow_region(mu, near, sensing_range + 1.0)
        if shadow is None:
            return shapely.Polygon()
        if not shadow.is_empty:
            view = view.difference(shadow)
    # strictly inside P, so that the goals on its boundary are seen from the vertices
    return view.buffer(-INSET, quad_segs=2) if not view.is_empty else view


def _entries(graph: VisibilityGraph, view: BaseGeometry) -> np.ndarray:
    """``ENTRY_SAMPLES`` points of ``∂V`` (those in ``P``)."""
    boundary = view.boundary
    arc = np.linspace(0.0, boundary.length, ENTRY_SAMPLES, endpoint=False)
    entries = shapely.get_coordinates(shapely.line_interpolate_point(boundary, arc))
    return entries[graph.contains(entries)] if entries.size else np.zeros((0, 2))


def _via(graph: VisibilityGraph, source: np.ndarray, goal: np.ndarray, entries: np.ndarray,
         count: int) -> list[np.ndarray]:
    """Polylines ``source → e → goal`` through the ``count`` entries ``e`` nearest to ``source``."""
    if entries.shape[0] == 0 or count <= 0:
        return []
    to_entry, length = graph.routes(source, entries)
    from_goal, _ = graph.routes(goal, entries)
    out = []
    for g in [int(g) for g in np.argsort(length) if math.isfinite(length[g])][:count]:
        first, second = to_entry[g], from_goal[g]
        if first is not None and second is not None:
            out.append(np.vstack([first, second[::-1][1:]]))
    return out


def seed_polylines(graph: VisibilityGraph, start: np.ndarray, mean: np.ndarray, sensing_range: float,
                   obstacles: Sequence[BaseGeometry], options: SeedOptions = SeedOptions(),
                   others: Sequence[np.ndarray] = ()) -> list[np.ndarray]:
    """Polylines start → ``x̂`` and start → ``e_k`` → ``x̂`` (module docstring, step 3); may be empty.

    ``others`` are the means of objects whose readings also inform the target (a correlated prior): for
    each, start → (an entry into its view) → ``x̂`` through its ``options.other_entries`` nearest entries.
    """
    if not graph.usable:
        return []
    source = np.asarray(start, dtype=float).reshape(2)
    if not bool(graph.contains(source)[0]):
        # a start within 2τ of the blocked set: route from the nearest point of P (pursuit checks the hop)
        source = np.asarray(shapely.get_coordinates(shapely.shortest_line(graph.domain, Point(*source))))[0]
        if not bool(graph.contains(source)[0]):
            return []
    view = view_region(graph, mean, sensing_range, obstacles)
    if view.is_empty:
        return []
    best = np.asarray(shapely.get_coordinates(shapely.shortest_line(view, Point(*np.asarray(mean, float)))))[0]
    out: list[np.ndarray] = []
    direct, _ = graph.routes(source, best[None, :])
    if direct[0] is not None:
        out.append(direct[0])
    out += _via(graph, source, best, _entries(graph, view), options.entries)
    for other in others:
        near = view_region(graph, other, sensing_range, obstacles)
        if not near.is_empty:
            out += _via(graph, source, best, _entries(graph, near), options.other_entries)
    return out


def seed_paths(free_space: FreeSpace, start: np.ndarray, mean: np.ndarray, sensing_range: float,
               obstacles: Sequence[BaseGeometry], step: float, options: SeedOptions = SeedOptions(),
               others: Sequence[np.ndarray] = (), margin: float = SEED_MARGIN) -> list[np.ndarray]:
    """Waypoint seeds ``(n_k, 2)`` (moves ``≤ step``, free in ``free_space``) from ``start`` toward the view
    of ``mean`` and its best reading, also through the views of ``others`` (:func:`seed_polylines`), all
    of it in ``free_space`` eroded by ``margin`` (:class:`InsetSpace`; a start closer than that to the
    blocked set gives no seed); an empty list when there is none."""
    inset = InsetSpace(free_space, margin)
    graph = VisibilityGraph(inset.region)
    x0 = np.asarray(start, dtype=float).reshape(2)
    out = []
    for polyline in seed_polylines(graph, x0, mean, sensing_range, obstacles, options, others):
        if not np.array_equal(polyline[0], x0):
            polyline = np.vstack([x0[None, :], polyline])
        path = pursue(polyline, inset, step, max_moves=options.max_moves)
        if path is not None and path.shape[0] >= 2:
            out.append(path)
    logger.debug("%d geodesic seed path(s) from %s", len(out), x0.tolist())
    return out


__all__ = ["COMFORT_MARGIN", "SEED_MARGIN", "InsetSpace", "SeedOptions", "SegmentTest", "VisibilityGraph", "pursue",
           "seed_paths", "seed_polylines", "tighten", "view_region"]
