r"""Where a path of ``m`` short straight moves can be when it ends in a given set (issue 18).

The lower bound of :mod:`rip_opt.informative.lower_bound` lets ``w(k)`` be any point of geodesic
distance ``≤ k δ`` from the start.  A real path is ``k`` straight chords of length ``≤ δ``, and round a
rounded wall end the chords cost more than the arc they replace, so near a corner the geodesic reach
is too generous by a few centimetres — enough, on some instances, to let the bound read an object one
step earlier than any path can (that step's prior ``det Σ`` is most of the cost).  This module computes
an outer approximation of the chord reach, restricted to the paths that end in a set ``S`` at step ``m``.

**The tube.**  Paths ``w(0..m)``, ``w(0) = x0``, ``‖w(k) − w(k−1)‖ ≤ δ``, every chord ``[w(k−1), w(k)]``
in ``D`` (the bound's domain, ``D ⊇ F``), ``w(m) ∈ S``.  Sets ``T_k ⊇ {w(k)}`` of every such path:

$$T_0 = \{x_0\},\qquad T_k = Z(T_{k-1}) \cap F_0 \cap G_k \cap (S \oplus B_{(m-k)\delta}),\qquad T_m \subseteq S,$$

then, backwards, $T_k \leftarrow T_k \cap (T_{k+1} \oplus B_\delta)$ (a move is at most $\delta$ long),

with $G_k$ the bound's geodesic reach at $k$ ($\bigcup_v \mathrm{Vis}(v) \cap B(v, k\delta - g(v))$) and $Z(P)$ an outer
approximation of ``{z : ∃ y ∈ P, [y, z] ⊆ D, ‖z − y‖ ≤ δ}``:

* ``T_1 = B(x0, δ) ∖ hidden(x0)`` (the bound's own visibility of the start).
* For $k \ge 2$, $T_{k-1}$ is split into its *far* part (farther than ``δ`` from every blocker of ``D``:
  a chord from there cannot meet one, so ``Z`` is the Minkowski sum ``far ⊕ B_δ`` exactly) and its
  *near* part, cut into cells ``P`` of side ``η``.  For a cell, ``Z(P) ⊆ (P ⊕ B_δ) ∖ ∪_O U_P(O)`` over the
  convex blockers ``O``, with the *umbra*
  $U_P(O) = \bigcap_{q \in \mathrm{vert}(\mathrm{hull}\,P)} \mathrm{shadow}(q, O)$: for ``z ∉ O``
  the set ``{q : [q, z] meets O}`` is convex (``{z + t (o − z) : o ∈ O, t ≥ 1}``), so when it holds every
  vertex of ``hull P`` it holds all of ``P`` and no chord from ``P`` reaches ``z``.  ``shadow(q, O)`` is
  taken as the convex hull of ``O`` and ``q + T (O − q)`` (inside the true shadow, which is convex; ``T``
  reaches the workspace's diameter).  A non-convex blocker is cut into convex pieces inside it
  (:func:`convex_pieces`); a chord that meets a piece meets the blocker, so each piece casts its own
  umbra (an umbra that only the union of two pieces casts is missed, which is valid).  The only slack
  is that ``z`` may be within ``δ`` of one point of ``P`` and visible from another: at most
  ``diam P`` of chord length per near step.
* Disks are polygons whose edges lie outside the circles (``buffer`` by ``δ / cos(π/64)``), the
  blockers lie inside ``F``'s blocked set, and every other set only drops points no path can be at:
  each ``T_k`` contains ``w(k)``.

An empty ``T_m`` proves that no path of ``m`` moves ends in ``S``; otherwise ``T_k`` bounds where such a
path is at step ``k`` (the bound's case split uses both).  Too many cells (``max_cells``) or a
deadline gives up, which only leaves the bound as it was.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.informative.convex_intersection import intersect_convex_groups
from rip_opt.world.geometry import box_gaps_squared

#: Quarter-circle segments of the chord disks; their radius is divided by ``cos(π/64)`` to enclose them.
_QUAD_SEGS = 16
#: Default side of the near cells (m).
CELL = 0.01
#: Default largest number of near cells over all steps of one tube.
MAX_CELLS = 20_000


def enclosing_buffer(geometry: Any, radius: Any) -> Any:
    """``geometry ⊕ B_radius`` as a polygon that contains it: round joins of 16 chords per quarter circle whose
    vertices lie on the circle of radius ``radius / cos(π/64)`` (every chord then clears the true circle).
    Vectorised like ``shapely.buffer`` (arrays of geometries and radii); a scalar ``radius ≤ 0`` returns
    ``geometry`` itself."""
    if np.ndim(radius) == 0 and radius <= 0:
        return geometry
    return shapely.buffer(geometry, enclosing_reach(radius), quad_segs=_QUAD_SEGS)


def convex_pieces(polygon: BaseGeometry) -> list[Polygon]:
    """Convex polygons inside ``polygon`` whose union is ``polygon``: its constrained Delaunay triangles, merged
    greedily while the union of two neighbours stays convex (Hertel–Mehlhorn).  A segment that meets a piece
    meets the polygon, so each piece may cast its own umbra.  Empty when shapely has no constrained
    triangulation (shapely < 2.1): the polygon then casts none, which is valid and only weaker."""
    triangulate = getattr(shapely, "constrained_delaunay_triangles", None)
    if triangulate is None or polygon.is_empty:
        return []
    pieces = [g for g in getattr(triangulate(polygon), "geoms", []) if g.area > 0]
    merged = True
    while merged and len(pieces) > 1:
        merged = False
        for a in range(len(pieces)):
            for b in range(a + 1, len(pieces)):
                if pieces[a].distance(pieces[b]) > 0:
                    continue
                union = pieces[a].union(pieces[b])
                if is_convex(union):
                    pieces[a] = shapely.simplify(union, 0.0) if not union.interiors else union
                    del pieces[b]
                    merged = True
                    break
            if merged:
                break
    return [p for p in pieces if isinstance(p, Polygon)]


def is_convex(polygon: BaseGeometry) -> bool:
    """A single non-empty polygon without holes whose convex hull adds no area (to 1e-9 relative)."""
    return (isinstance(polygon, Polygon) and not polygon.interiors and not polygon.is_empty
            and polygon.convex_hull.area <= polygon.area * (1 + 1e-9))


def enclosing_reach(radius: Any) -> Any:
    """The largest distance :func:`enclosing_buffer` reaches out to (scalar or array)."""
    return radius / math.cos(math.pi / (4 * _QUAD_SEGS))


def _polygonal(geometry: BaseGeometry) -> BaseGeometry:
    """``geometry`` as polygons: lower-dimensional parts (points, segments where sets touch) are kept as
    polygons a hair (10⁻⁹ m) wide, so that no position is lost and the overlays stay polygonal."""
    if geometry.is_empty:
        return Polygon()
    if not geometry.is_valid:
        geometry = shapely.make_valid(geometry)
    parts = [g for g in getattr(geometry, "geoms", [geometry]) if not g.is_empty]
    areas = [g for g in parts if g.geom_type in ("Polygon", "MultiPolygon")]
    thin = [g.buffer(1e-9) for g in parts if g.geom_type not in ("Polygon", "MultiPolygon")]
    if not thin and len(areas) == 1:
        return areas[0]
    return shapely.union_all(areas + thin)


@dataclass(frozen=True)
class ChordTube:
    """The sets ``T_1..T_m`` of the module docstring (``sets[k − 1] = T_k``), ``T_m ⊆ S``.

    ``certified_empty`` is true when ``T_m`` is empty (no path of ``m`` moves ends in ``S``);
    ``complete`` is false when the cell budget ran out (then the sets are not computed and nothing is
    claimed); ``cells`` counts the near cells used."""

    sets: tuple[BaseGeometry, ...]
    complete: bool
    cells: int

    @property
    def certified_empty(self) -> bool:
        return self.complete and (not self.sets or self.sets[-1].is_empty)


def _convex_gaps(points: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """Distance from every row of ``points`` to the convex polygon with vertices ``ring`` (0 inside)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    ab = b - a
    rel = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("nrk,rk->nr", rel, ab) / np.maximum(np.einsum("rk,rk->r", ab, ab), 1e-300), 0.0, 1.0)
    dist = np.hypot(*(rel - t[:, :, None] * ab[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    cross = ab[None, :, 0] * rel[:, :, 1] - ab[None, :, 1] * rel[:, :, 0]
    inside = np.all(cross >= 0, axis=1) | np.all(cross <= 0, axis=1)
    return np.where(inside, 0.0, dist)


def _shadows(points: np.ndarray, ring: np.ndarray, depth: float) -> np.ndarray:
    """A subset of ``shadow(q, O)`` (``{q + t (o − q) : o ∈ O, t ≥ 1}``) for every row ``q`` of ``points``
    outside the convex ``O`` (vertices ``ring``) that holds every point of it within ``depth`` of ``q`` and
    outside ``O``, as the vertices ``(n, 5, 2)`` of the pentagon
    ``t₁, q + 2 depth u₁, q + 2 depth u, q + 2 depth u₂, t₂`` with ``t₁, t₂`` the
    vertices where the tangent rays from ``q`` touch ``O``, ``u₁, u₂`` their unit directions and ``u``
    their bisector.  Each corner lies in the (convex) shadow — a ray from ``q`` in a direction of the cone
    meets ``O`` within ``depth`` and stays in the shadow beyond — and the far side is ``≥ 2 depth cos(π/4)``
    from ``q`` because the cone is narrower than ``π``; the pentagon is convex."""
    centre = ring.mean(axis=0)
    rel = ring[None, :, :] - points[:, None, :]
    axis = centre[None, :] - points
    angle = np.arctan2(axis[:, None, 0] * rel[:, :, 1] - axis[:, None, 1] * rel[:, :, 0],
                       np.einsum("nk,nrk->nr", axis, rel))
    t1 = ring[np.argmin(angle, axis=1)]
    t2 = ring[np.argmax(angle, axis=1)]
    u1 = (t1 - points) / np.hypot(*(t1 - points).T)[:, None]
    u2 = (t2 - points) / np.hypot(*(t2 - points).T)[:, None]
    mid = u1 + u2
    mid /= np.maximum(np.hypot(*mid.T), 1e-300)[:, None]
    reach = 2.0 * depth
    return np.stack([t1, points + reach * u1, points + reach * mid, points + reach * u2, t2], axis=1)


def _intersect_groups(shadows: np.ndarray, owner: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per ``owner`` (owners sorted) a subset of the intersection of its points' true shadows, from their
    pentagons ``shadows (n, 5, 2)`` (:func:`_shadows`): ``(owners, intersections)``, ``None`` for an empty one.

    The first pentagon is clipped by the two tangent rays and the chord ``t₂ t₁`` of each other one (its
    edges 0, 3 and 4; :mod:`rip_opt.informative.convex_intersection`).  Beyond the chord and between the
    tangent rays every point is in the true shadow of that ``q`` (the segment from ``q`` crosses the chord,
    which lies in the convex ``O``), so the result lies in every true shadow; the others' far sides, which
    would only cut it more than ``depth`` away from the cell (outside the workspace), are not applied."""
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    lengths = np.diff(np.r_[starts, owner.size])
    return owner[starts], intersect_convex_groups(shadows, starts, lengths, edges=(0, 3, 4))


def _umbrae(cells: np.ndarray, blockers: tuple[BaseGeometry, ...], convex: np.ndarray, depth: float,
            reach: float) -> np.ndarray:
    """Per cell, the union of its umbrae ``U_P(O)`` over the convex blockers within ``reach`` of it (module
    docstring; a blocker farther than ``reach`` hides nothing of ``P ⊕ B_reach``), ``None`` for none.

    The source polygon is the cell's bounding box (it contains the cell, so its umbra is a subset of the
    cell's); where a corner of the box lies on or in the blocker, the cell's convex hull (whose vertices
    are points of the cell, outside the blocker) is used instead."""
    out = np.full(cells.shape[0], None, dtype=object)
    bounds = shapely.bounds(cells)
    corners = np.stack([bounds[:, [0, 1]], bounds[:, [2, 1]], bounds[:, [2, 3]], bounds[:, [0, 3]]], axis=1)
    flat = corners.reshape(-1, 2)
    owner_box = np.repeat(np.arange(cells.shape[0]), 4)
    for m, blocker in enumerate(blockers):
        if not convex[m]:
            continue
        # the distance of the boxes is a lower bound of the distance: only cells whose box is near are asked
        gaps = box_gaps_squared(bounds[:, 0], bounds[:, 1], bounds[:, 2], bounds[:, 3], *blocker.bounds)
        candidates = np.flatnonzero(gaps <= reach * reach)
        if candidates.size == 0:
            continue
        near = np.zeros(cells.shape[0], dtype=bool)
        near[candidates] = np.asarray(shapely.distance(blocker, cells[candidates]), dtype=float) <= reach
        if not np.any(near):
            continue
        ring = np.asarray(blocker.exterior.coords)[:-1]
        corner_rows = np.flatnonzero(near[owner_box])  # the corners of the near cells only
        bad = np.zeros(cells.shape[0], dtype=bool)
        np.logical_or.at(bad, owner_box[corner_rows], _convex_gaps(flat[corner_rows], ring) <= 1e-9)
        rows = (near & ~bad)[owner_box]
        groups = [(flat[rows], owner_box[rows])]
        hull_cells = np.flatnonzero(near & bad)
        if hull_cells.size:
            coords, index = shapely.get_coordinates(shapely.convex_hull(cells[hull_cells]), return_index=True)
            owner = hull_cells[index]
            spoiled = np.zeros(cells.shape[0], dtype=bool)
            np.logical_or.at(spoiled, owner, _convex_gaps(coords, ring) <= 1e-9)
            keep = ~spoiled[owner]
            groups.append((coords[keep], owner[keep]))
        for pts, owner in groups:
            if owner.size == 0:
                continue
            order = np.argsort(owner, kind="stable")
            who, inter = _intersect_groups(_shadows(pts[order], ring, depth), owner[order])
            for c, g in zip(who.tolist(), inter.tolist(), strict=True):
                if g is None or g.is_empty:
                    continue
                out[c] = g if out[c] is None else out[c].union(g)
    return out


def _clip_boxes(boxes: np.ndarray, region: BaseGeometry) -> np.ndarray:
    """The non-empty ``box ∩ region``: a box inside ``region`` is kept as it is, one outside is dropped, and
    only those on its boundary are intersected (one GEOS overlay per box was most of the near cells' cost)."""
    shapely.prepare(region)
    inside = np.asarray(shapely.covers(region, boxes), dtype=bool)
    touching = np.asarray(shapely.intersects(region, boxes), dtype=bool) & ~inside
    cut = shapely.intersection(boxes[touching], region)
    cut = cut[~np.asarray(shapely.is_empty(cut), dtype=bool)]
    return np.concatenate([boxes[inside], cut])


def chord_tube(start: np.ndarray, step: float, target: BaseGeometry, moves: int, *, free: BaseGeometry,
               start_hidden: BaseGeometry, geodesic_reach: Callable[[int, BaseGeometry], BaseGeometry],
               blockers: tuple[BaseGeometry, ...],
               convex: np.ndarray, depth: float, cell: float = CELL, max_cells: int = MAX_CELLS,
               deadline: float = math.inf) -> ChordTube:
    """The tube ``T_1..T_moves`` of paths from ``start`` with moves ``≤ step`` that end in ``target`` at step
    ``moves`` (module docstring).

    ``free`` is the component ``F0`` of the free space, ``start_hidden`` a region the start cannot see
    (``hidden(x0)``), ``geodesic_reach(k, window)`` returns ``G_k ∩ window`` (a superset is fine),
    ``blockers`` / ``convex`` / ``depth`` are the bound domain's grown obstacles, their convexity and
    the shadow depth.  Past ``deadline`` (a ``time.perf_counter()`` value) the tube gives up (incomplete).
    """
    if moves < 1 or target.is_empty:
        return ChordTube((), True, 0)
    # non-convex blockers cast their umbrae piece by piece (convex pieces inside them)
    split: list[BaseGeometry] = []
    for blocker, is_convex in zip(blockers, convex, strict=True):
        split.extend([blocker] if is_convex else convex_pieces(blocker))
    blockers, convex = tuple(split), np.ones(len(split), dtype=bool)
    delta = float(step)
    x0 = np.asarray(start, dtype=float).reshape(2)
    near_zone = shapely.union_all([enclosing_buffer(b, delta) for b in blockers]) if blockers else Polygon()
    sets: list[BaseGeometry] = []
    used = 0
    current: BaseGeometry = Point(*x0)
    for k in range(1, moves + 1):
        if time.perf_counter() > deadline:
            return ChordTube((), False, used)
        window = target if k == moves else enclosing_buffer(target, (moves - k) * delta)
        if k == 1:
            reach = enclosing_buffer(Point(*x0), delta)
            if not start_hidden.is_empty:
                reach = reach.difference(start_hidden)
        else:
            far = current.difference(near_zone) if not near_zone.is_empty else current
            near = current.intersection(near_zone) if not near_zone.is_empty else Polygon()
            pieces = [enclosing_buffer(far, delta)] if not far.is_empty else []
            if not near.is_empty:
                x_lo, y_lo, x_hi, y_hi = near.bounds
                xs = np.arange(x_lo, x_hi, cell)
                ys = np.arange(y_lo, y_hi, cell)
                if used + xs.size * ys.size > 4 * max_cells:
                    return ChordTube((), False, used)
                gx, gy = np.meshgrid(xs, ys, indexing="ij")
                boxes = shapely.box(gx.ravel(), gy.ravel(), gx.ravel() + cell, gy.ravel() + cell)
                cells = _clip_boxes(boxes, near)
                used += cells.size
                if used > max_cells:
                    return ChordTube((), False, used)
                if time.perf_counter() > deadline:
                    return ChordTube((), False, used)
                grown = enclosing_buffer(cells, delta)
                shade = _umbrae(cells, blockers, convex, depth, enclosing_reach(delta))
                hit = np.flatnonzero(np.array([s is not None for s in shade], dtype=bool))
                if hit.size:
                    grown[hit] = shapely.difference(grown[hit], shade[hit])
                pieces.extend(grown.tolist())
            reach = shapely.union_all(pieces) if pieces else Polygon()
        current = reach.intersection(free).intersection(window)
        if not current.is_empty:
            current = current.intersection(geodesic_reach(k, window))
        current = _polygonal(current)
        sets.append(current)
        if current.is_empty:
            sets.extend(Polygon() for _ in range(k, moves))
            return ChordTube(tuple(sets), True, used)
    # backward: w(k) is within δ of w(k + 1) ∈ T_{k+1}
    for k in range(moves - 2, -1, -1):
        sets[k] = _polygonal(sets[k].intersection(enclosing_buffer(sets[k + 1], delta)))
    return ChordTube(tuple(sets), True, used)
