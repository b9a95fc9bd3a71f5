"""Convex free-space cells around the segments of a tree path (docs/concepts/informative-planning.md#refinement).

For the segment ``S_k = [w(k), w(k+1)]`` of the tree path the cell is a convex polygon

    C_k = B_k ∩ { w : n_j · w ≤ c_j, j = 1..m },

``B_k`` the box of the segment's bounding box grown by ``margin``, with these half-planes:

1. the target's disk ``B(μ_i, R)``, ``R = ρ_i + r·BUFFER_INFLATION`` (it contains the polygonal
   disk the free space removes): with ``q`` the point of ``S_k`` nearest to ``μ_i`` and
   ``n = (μ_i − q)/‖μ_i − q‖``, the tangent half-plane ``n·w ≤ n·μ_i − R − clearance``;
2. the blocked set ``K_k = B_k ∖ free space`` (the boundary eroded by ``r``, every planning obstacle
   dilated by ``r``, the object disks), and — for a *visibility cell* — the shadows of
   :mod:`rip_opt.informative.visibility`: while ``C_k ∩ K_k ≠ ∅``, take the pair of nearest points
   ``q ∈ S_k``, ``p ∈ C_k ∩ K_k`` (distance ``d``) and add ``n·w ≤ n·p − min(clearance, d/2)`` with
   ``n = (p − q)/d``.

Every added half-plane holds all of ``S_k`` strictly (``n·s ≤ n·q < n·p`` for ``s ∈ S_k`` by the
projection property of the convex ``S_k``) and removes the nearest remaining blocked point, so the
loop ends with ``S_k ⊂ C_k`` and ``C_k ∩ K_k = ∅``; a convex piece of ``K_k`` goes with one plane.
Half-planes that no longer touch the final polygon are dropped.  A segment that touches the blocked
set (``d ≤ min_gap``) or a loop that does not end within ``max_planes`` planes yields no cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from rip_opt.errors import GeometryError

#: Distance (m) below which a tree segment counts as touching the blocked set.
MIN_GAP = 1e-7


@dataclass(frozen=True, eq=False)
class Cell:
    """One convex cell ``{w : A w ≤ b}`` (unit row normals) and its polygon.

    ``visibility`` is true when the cell was also cut away from the object's shadows.
    """

    a: np.ndarray
    b: np.ndarray
    polygon: Polygon
    visibility: bool

    def __post_init__(self) -> None:
        for name in ("a", "b"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def rows(self) -> int:
        return int(self.a.shape[0])

    def contains(self, points: object, tol: float = 1e-9) -> np.ndarray:
        """``(n,)`` bool: ``A w ≤ b + tol`` for each point."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.all(pts @ self.a.T <= self.b + tol, axis=1)


@dataclass(frozen=True)
class CellFailure:
    """Why no cell could be grown around a segment."""

    reason: str


def _segment_geometry(start: np.ndarray, end: np.ndarray) -> BaseGeometry:
    if np.allclose(start, end, rtol=0.0, atol=1e-12):
        return Point(float(start[0]), float(start[1]))
    return LineString([start, end])


def _nearest_on_segment(start: np.ndarray, end: np.ndarray, point: np.ndarray) -> np.ndarray:
    d = end - start
    length2 = float(d @ d)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, float((point - start) @ d) / length2))
    return start + t * d


def _half_plane(normal: np.ndarray, offset: float, center: np.ndarray, size: float) -> Polygon:
    """The part of ``normal·w ≤ offset`` within the square of half-side ``size`` around ``center``'s foot."""
    excess = float(normal @ center) - offset
    foot = center - excess * normal
    size = size + abs(excess)
    tangent = np.array([-normal[1], normal[0]])
    back = foot - 2.0 * size * normal
    return Polygon([foot + size * tangent, back + size * tangent, back - size * tangent, foot - size * tangent])


def _prune(a: np.ndarray, b: np.ndarray, polygon: Polygon, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``A w ≤ b`` that touch ``polygon`` (within ``tol``); the others are redundant."""
    vertices = np.asarray(polygon.exterior.coords)[:-1]
    slack = np.max(vertices @ a.T - b, axis=0)
    keep = slack >= -tol
    return a[keep], b[keep]


def grow_cell(
    start: object,
    end: object,
    blocked: BaseGeometry,
    *,
    margin: float,
    clearance: float,
    disk_center: object | None = None,
    disk_radius: float = 0.0,
    visibility: bool = False,
    max_planes: int = 48,
) -> Cell | CellFailure:
    """The convex cell of the segment ``start → end`` against ``blocked`` (module docstring).

    ``blocked`` may extend beyond the box; only its part inside the box matters.  ``disk_center`` and
    ``disk_radius`` give the target's disk, excluded by one tangent half-plane.
    """
    s = np.asarray(start, dtype=float).reshape(2)
    e = np.asarray(end, dtype=float).reshape(2)
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(e))):
        raise GeometryError("cell segment ends must be finite")
    if not (math.isfinite(margin) and margin > 0 and math.isfinite(clearance) and clearance > 0):
        raise GeometryError(f"margin and clearance must be positive, got {margin} and {clearance}")
    lo = np.minimum(s, e) - margin
    hi = np.maximum(s, e) + margin
    rows: list[np.ndarray] = [np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, -1.0])]
    rhs: list[float] = [float(hi[0]), float(-lo[0]), float(hi[1]), float(-lo[1])]
    cell: BaseGeometry = box(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    size = 4.0 * float(np.hypot(*(hi - lo)))
    center = 0.5 * (lo + hi)
    segment = _segment_geometry(s, e)

    if disk_center is not None and disk_radius > 0.0:
        mu = np.asarray(disk_center, dtype=float).reshape(2)
        q = _nearest_on_segment(s, e, mu)
        gap = float(np.hypot(*(mu - q)))
        if gap - disk_radius <= MIN_GAP:
            return CellFailure(f"the segment {s.tolist()} -> {e.tolist()} enters the target's disk of radius "
                               f"{disk_radius:.3g} m around {mu.tolist()}")
        n = (mu - q) / gap
        offset = float(n @ mu) - disk_radius - min(clearance, 0.5 * (gap - disk_radius))
        rows.append(n)
        rhs.append(offset)
        cell = cell.intersection(_half_plane(n, offset, center, size))

    remaining = blocked.intersection(cell) if not blocked.is_empty else shapely.GeometryCollection()
    planes = 0
    while not remaining.is_empty:
        if planes >= max_planes:
            return CellFailure(f"the cell of segment {s.tolist()} -> {e.tolist()} needed more than {max_planes} "
                               "half-planes")
        on_segment, on_blocked = nearest_points(segment, remaining)
        q = np.array([on_segment.x, on_segment.y])
        p = np.array([on_blocked.x, on_blocked.y])
        d = float(np.hypot(*(p - q)))
        if d <= MIN_GAP:
            what = "the object's shadow" if visibility else "an obstacle or the boundary"
            return CellFailure(f"the segment {s.tolist()} -> {e.tolist()} touches {what}")
        n = (p - q) / d
        offset = float(n @ p) - min(clearance, 0.5 * d)
        rows.append(n)
        rhs.append(offset)
        cell = cell.intersection(_half_plane(n, offset, center, size))
        remaining = remaining.intersection(cell)
        planes += 1

    if not isinstance(cell, Polygon) or cell.is_empty:
        return CellFailure(f"the cell of segment {s.tolist()} -> {e.tolist()} is empty")
    a, b = _prune(np.array(rows), np.array(rhs), cell, tol=1e-9 * max(1.0, size))
    result = Cell(a, b, cell, visibility)
    if not bool(np.all(result.contains(np.vstack([s, e]), tol=1e-9))):
        return CellFailure(f"the cell of segment {s.tolist()} -> {e.tolist()} does not contain it")
    return result
