"""Vectorised geometric queries shared by the planners, the controllers and the simulator.

All functions take points as arrays of shape ``(n, 2)`` (a single point ``(2,)`` is accepted and
promoted) and use shapely 2's vectorised predicates on prepared geometries.

Signed distance of a point ``x`` to a closed set ``O`` (docs/concepts/models.md#workspace,
docs/concepts/reactive-control.md#safety-filter):
``sd(x, O) = dist(x, ∂O)`` if ``x ∉ O`` and ``−dist(x, ∂O)`` if ``x ∈ O``; its gradient is the unit
vector from the nearest boundary point to ``x`` (pointing away from ``O``), i.e. ``∇sd = (x − π(x)) / sd``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError


def as_points(points: object, what: str = "points") -> np.ndarray:
    """Validate and return an ``(n, 2)`` float array of finite points."""
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise GeometryError(f"{what}: expected shape (n, 2), got {np.asarray(points).shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{what}: coordinates must be finite (no NaN or inf)")
    return arr


def union_of(geometries: Iterable[BaseGeometry]) -> BaseGeometry:
    """Union of geometries (an empty geometry when there are none)."""
    geoms = [g for g in geometries if g is not None and not g.is_empty]
    if not geoms:
        return shapely.GeometryCollection()
    return shapely.union_all(geoms)


def box_gaps_squared(lo_x: np.ndarray, lo_y: np.ndarray, hi_x: np.ndarray, hi_y: np.ndarray,
                     x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """Squared distances ``g_x² + g_y²`` between the boxes ``[lo_x, hi_x] × [lo_y, hi_y]`` (arrays; a point is a
    box with ``lo = hi``) and the box ``[x0, x1] × [y0, y1]``, with ``g_x = max(lo_x − x1, x0 − hi_x, 0)`` and
    ``g_y`` alike (0 where they overlap): a lower bound of the squared distance of anything inside them, the
    cheap test before an exact one."""
    gx = np.maximum(np.maximum(lo_x - x1, x0 - hi_x), 0.0)
    gy = np.maximum(np.maximum(lo_y - y1, y0 - hi_y), 0.0)
    return gx * gx + gy * gy


def unique_rows(points: np.ndarray) -> np.ndarray:
    """The distinct rows of an ``(n, 2)`` float array in lexicographic order (``x``, then ``y``): the values of
    ``np.unique(points, axis=0)`` by one stable ``lexsort`` and a comparison with the previous row (``unique``
    with an axis sorts a structured view, 5–10× slower on the few hundred scan hits of a hull update).  Of
    equal rows one is kept; ``−0.0`` and ``0.0`` are equal, and ``0.0`` is what remains."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2) + 0.0  # + 0.0: −0.0 becomes 0.0
    if pts.shape[0] < 2:
        return pts
    ordered = pts[np.lexsort((pts[:, 1], pts[:, 0]))]
    fresh = np.empty(ordered.shape[0], dtype=bool)
    fresh[0] = True
    np.any(ordered[1:] != ordered[:-1], axis=1, out=fresh[1:])
    return ordered[fresh]


def segments(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """An array of shapely LineStrings ``starts[k] → ends[k]`` (degenerate ones become points)."""
    coords = np.stack([starts, ends], axis=1)
    lines = shapely.linestrings(coords)
    same = np.all(starts == ends, axis=1)
    if np.any(same):
        lines[same] = shapely.points(starts[same])
    return lines


def _nearest_boundary_points(points: np.ndarray, geometry: BaseGeometry) -> np.ndarray:
    """The point of ``∂geometry`` nearest to each point, as an ``(n, 2)`` array."""
    boundary = geometry.boundary
    pts = shapely.points(points)
    lines = shapely.shortest_line(pts, boundary)
    coords = shapely.get_coordinates(lines).reshape(-1, 2, 2)
    return coords[:, 1, :]


def signed_distances(points: object, geometries: Sequence[BaseGeometry]) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance from each point to each geometry and its gradient.

    Returns ``d`` of shape ``(n, m)`` (negative inside geometry ``j``) and ``grad`` of shape
    ``(n, m, 2)`` with ``∇sd = sign · (x − π_j(x)) / ‖x − π_j(x)‖``, π_j the nearest boundary point.
    On the boundary itself (distance 0) the gradient is the outward direction from the geometry's
    centroid, so it is never NaN.
    """
    pts = as_points(points)
    n, m = pts.shape[0], len(geometries)
    dist = np.zeros((n, m))
    grad = np.zeros((n, m, 2))
    for j, geom in enumerate(geometries):
        shapely.prepare(geom)
        nearest = _nearest_boundary_points(pts, geom)
        delta = pts - nearest
        norm = np.linalg.norm(delta, axis=1)
        inside = shapely.contains_xy(geom, pts[:, 0], pts[:, 1])
        sign = np.where(inside, -1.0, 1.0)
        dist[:, j] = sign * norm
        safe = norm > 1e-12
        direction = np.zeros_like(delta)
        direction[safe] = delta[safe] / norm[safe, None]
        if not np.all(safe):
            c = geom.centroid
            out = pts[~safe] - np.array([c.x, c.y])
            out_norm = np.linalg.norm(out, axis=1, keepdims=True)
            direction[~safe] = np.where(out_norm > 1e-12, out / np.maximum(out_norm, 1e-12), [1.0, 0.0])
            sign[~safe] = 1.0
        grad[:, j, :] = sign[:, None] * direction
    return dist, grad


def signed_distance(points: object, geometries: Sequence[BaseGeometry]) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance to the nearest of ``geometries`` and its gradient: ``(n,)`` and ``(n, 2)``.

    With no geometries the distance is ``+inf`` and the gradient zero.
    """
    pts = as_points(points)
    if not geometries:
        return np.full(pts.shape[0], np.inf), np.zeros((pts.shape[0], 2))
    dist, grad = signed_distances(pts, geometries)
    j = np.argmin(dist, axis=1)
    rows = np.arange(pts.shape[0])
    return dist[rows, j], grad[rows, j, :]


class SightChecker:
    """Line-of-sight queries against a fixed set of obstacle geometries.

    ``visible(a, b)[k]`` is true iff the closed segment ``a[k] → b[k]`` meets no obstacle
    (docs/concepts/models.md#camera: the camera sees object ``i`` from ``x`` iff the segment ``x → p_i`` crosses no
    obstacle).
    """

    def __init__(self, geometries: Iterable[BaseGeometry]) -> None:
        self._union = union_of(geometries)
        if not self._union.is_empty:
            shapely.prepare(self._union)

    @property
    def is_empty(self) -> bool:
        return bool(self._union.is_empty)

    def visible(self, starts: object, ends: object) -> np.ndarray:
        """Boolean array: segment ``starts[k] → ends[k]`` is unobstructed."""
        a = as_points(starts, "starts")
        b = as_points(ends, "ends")
        if a.shape[0] == 1 and b.shape[0] > 1:
            a = np.repeat(a, b.shape[0], axis=0)
        if b.shape[0] == 1 and a.shape[0] > 1:
            b = np.repeat(b, a.shape[0], axis=0)
        if a.shape != b.shape:
            raise GeometryError(f"starts and ends must have the same shape, got {a.shape} and {b.shape}")
        if self.is_empty:
            return np.ones(a.shape[0], dtype=bool)
        return ~shapely.intersects(self._union, segments(a, b))


def line_of_sight(starts: object, ends: object, geometries: Iterable[BaseGeometry]) -> np.ndarray:
    """Convenience wrapper: ``SightChecker(geometries).visible(starts, ends)``."""
    return SightChecker(geometries).visible(starts, ends)


def disk_clearances(center: object, radius: float, boundary: BaseGeometry,
                    geometries: Sequence[BaseGeometry]) -> tuple[float, np.ndarray]:
    """Exact clearance of the disk ``B(center, radius)``: to the boundary (positive inside) and to each geometry.

    ``clearance_j = sd(center, O_j) − radius`` (negative when the disk overlaps ``O_j``) and
    ``clearance_∂Ω = ±dist(center, ∂Ω) − radius`` (sign + inside Ω).
    """
    p = shapely.points(as_points(center, "center")[0])
    return boundary_clearance(p, radius, boundary), obstacle_clearances(p, radius, geometries)


def boundary_clearance(point: shapely.Point, radius: float, boundary: BaseGeometry,
                       exterior: BaseGeometry | None = None) -> float:
    """``±dist(point, ∂Ω) − radius`` (sign + inside ``boundary``); ``exterior``: the boundary's exterior
    ring when the caller keeps it (shapely builds a new ring object at every ``.exterior``)."""
    d_wall = float(shapely.distance(point, boundary.exterior if exterior is None else exterior))
    if not shapely.contains(boundary, point):
        d_wall = -d_wall
    return d_wall - radius


def obstacle_clearances(point: shapely.Point, radius: float, geometries: Sequence[BaseGeometry] | np.ndarray
                        ) -> np.ndarray:
    """``sd(point, O_j) − radius`` for each geometry (negative inside, via the distance to its boundary)."""
    if len(geometries) == 0:
        return np.zeros(0)
    geoms = geometries if isinstance(geometries, np.ndarray) else np.asarray(list(geometries), dtype=object)
    dist = shapely.distance(geoms, point)  # a fresh float64 array (the trace's hot path: method calls only)
    inside = dist == 0
    if inside.any():
        dist[inside] = -shapely.distance(shapely.boundary(geoms[inside]), point)
    dist -= radius
    return dist
