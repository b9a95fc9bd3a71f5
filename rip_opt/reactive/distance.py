"""Vectorised signed distance from one point to many polygons (the control loop's hot path).

The polygons' edges are stacked once into one array; a query computes the distance to every edge in
one numpy pass, reduces per polygon, and decides inside/outside by the crossing number.  Signed
distance is negative inside, its gradient is the unit vector away from the nearest boundary point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.reactive.kernels import KERNELS

_NO_NEAREST = np.empty((0, 2))
_NO_NEAREST.setflags(write=False)


def exterior_vertices(geometry: BaseGeometry) -> np.ndarray:
    """Exterior ring vertices ``(m, 2)`` (without the closing repeat) of a polygonal geometry."""
    if geometry.geom_type == "Polygon":
        ring = geometry.exterior
    elif geometry.geom_type == "MultiPolygon":
        ring = max(shapely.get_parts(geometry), key=lambda g: g.area).exterior
    else:
        raise GeometryError(f"expected a polygonal obstacle geometry, got {geometry.geom_type}")
    return np.asarray(ring.coords, dtype=float)[:-1]


@dataclass(frozen=True)
class EdgeSet:
    """Edges of ``k`` polygons stacked: starts ``a``, ends ``b``, and where each polygon begins.

    What a query needs that does not depend on the query point (edge vectors ``b − a``, their squared
    lengths, which polygon each edge belongs to) is computed once, at construction.
    """

    a: np.ndarray
    b: np.ndarray
    starts: np.ndarray
    _ab: np.ndarray = field(init=False, repr=False, compare=False)
    _denom: np.ndarray = field(init=False, repr=False, compare=False)
    _dy: np.ndarray = field(init=False, repr=False, compare=False)
    _owner: np.ndarray = field(init=False, repr=False, compare=False)
    _position: np.ndarray = field(init=False, repr=False, compare=False)
    _negated_position: np.ndarray = field(init=False, repr=False, compare=False)
    _columns: tuple[np.ndarray, ...] = field(init=False, repr=False, compare=False)
    _tiles: dict[int, EdgeSet] = field(init=False, repr=False, compare=False)
    _starts64: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        ab = self.b - self.a
        denom = np.einsum("ij,ij->i", ab, ab)
        object.__setattr__(self, "_ab", ab)
        object.__setattr__(self, "_denom", np.where(denom > 0, denom, 1.0))
        object.__setattr__(self, "_dy", np.where(ab[:, 1] != 0, ab[:, 1], 1.0))
        owner = np.zeros(len(self.a), dtype=int)
        if len(self.starts) > 1:
            owner[self.starts[1:]] = 1
        object.__setattr__(self, "_owner", np.cumsum(owner))
        object.__setattr__(self, "_position", np.arange(len(self.a)))
        object.__setattr__(self, "_negated_position", -self._position)
        object.__setattr__(self, "_tiles", {})  # the tiled copies of distances_and_gradients, by count
        object.__setattr__(self, "_starts64", np.ascontiguousarray(self.starts, dtype=np.int64))  # compiled loop's
        # contiguous coordinate columns (a_x, a_y, (b − a)_x, (b − a)_y, b_y): one-dimensional
        # arithmetic in the query instead of einsum over (n, 2) rows
        object.__setattr__(self, "_columns", tuple(np.ascontiguousarray(c) for c in
                                                   (self.a[:, 0], self.a[:, 1], ab[:, 0], ab[:, 1], self.b[:, 1])))

    @property
    def count(self) -> int:
        return len(self.starts)

    @classmethod
    def from_geometries(cls, geometries: Sequence[BaseGeometry]) -> EdgeSet:
        return cls.from_vertices([exterior_vertices(g) for g in geometries])

    @classmethod
    def from_vertices(cls, polygons: Sequence[np.ndarray]) -> EdgeSet:
        if not polygons:
            return cls(np.empty((0, 2)), np.empty((0, 2)), np.empty(0, dtype=int))
        a = np.vstack(polygons)
        b = np.vstack([np.roll(v, -1, axis=0) for v in polygons])
        starts = np.cumsum([0] + [len(v) for v in polygons[:-1]])
        return cls(a, b, starts.astype(int))

    def signed_distance(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distances ``(k,)``, gradients ``(k, 2)`` and nearest boundary points ``(k, 2)``.

        Per edge ``t = clip((p − a)·(b − a) / ‖b − a‖², 0, 1)`` and the nearest point ``a + t (b − a)``;
        per polygon the edge of least distance (the first such edge on ties), found for all polygons
        at once by segment reductions; inside when the ray ``p + (s, 0)``, ``s > 0``, crosses the
        boundary an odd number of times.
        """
        sd, grad, nx, ny = self._query(point)
        nearest = np.empty((len(sd), 2))
        nearest[:, 0] = nx
        nearest[:, 1] = ny
        return sd, grad, nearest

    def distance_and_gradient(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The signed distances and gradients of :meth:`signed_distance` (the same arrays) without the
        nearest points (the control step's queries need only these)."""
        sd, grad, _, _ = self._query(point)
        return sd, grad

    def distances_and_gradients(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`distance_and_gradient` at each row of ``points`` ``(P, 2)`` in one pass: signed distances
        ``(P, k)`` and gradients ``(P, k, 2)``, row ``i`` the same floats as a query at ``points[i]``.

        The edges are tiled ``P`` times (once per count, kept) and each copy is queried with its own point
        by the same elementwise arithmetic, so a few points cost about one query over more edges."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        n_points, k, m = pts.shape[0], self.count, len(self.a)
        if k == 0:
            return np.empty((n_points, 0)), np.empty((n_points, 0, 2))
        if KERNELS is not None:
            sd, grad, _ = self._compiled_query(KERNELS, pts, nearest=False)
            return sd.reshape(n_points, k), grad.reshape(n_points, k, 2)
        tiled = self._tiles.get(n_points)
        if tiled is None:
            tiled = self._tiles[n_points] = EdgeSet(np.tile(self.a, (n_points, 1)), np.tile(self.b, (n_points, 1)),
                                                    (self.starts[None, :] + m * np.arange(n_points)[:, None]).ravel())
        sd, grad, _, _ = tiled._query_xy(np.repeat(pts[:, 0], m), np.repeat(pts[:, 1], m),
                                         np.repeat(pts[:, 0], k), np.repeat(pts[:, 1], k))
        return sd.reshape(n_points, k), grad.reshape(n_points, k, 2)

    def _query(self, point: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(sd, grad, nearest x, nearest y)`` of :meth:`signed_distance`."""
        if self.count == 0:
            return np.empty(0), np.empty((0, 2)), np.empty(0), np.empty(0)
        p = np.asarray(point, dtype=float)
        if KERNELS is not None:
            sd, grad, near = self._compiled_query(KERNELS, p[:2], nearest=True)
            return sd, grad, near[:, 0], near[:, 1]
        px, py = float(p[0]), float(p[1])
        return self._query_xy(px, py, px, py)

    def _compiled_query(self, kernels: ModuleType, points: np.ndarray,
                        nearest: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_query_xy`'s signed distances ``(P·k,)``, gradients ``(P·k, 2)`` and nearest points (or an
        empty array) at the rows of ``points`` by the compiled loop (:mod:`rip_opt.reactive.kernels`): the
        same floats, without the per-edge temporaries or the tiled copies."""
        cells = (points.size // 2) * self.count
        sd = np.empty(cells)
        grad = np.empty((cells, 2))
        near = np.empty((cells, 2)) if nearest else _NO_NEAREST
        ax, ay, abx, aby, by = self._columns
        kernels.polygon_distances(np.ascontiguousarray(points, dtype=float), ax, ay, abx, aby, by, self._denom,
                                  self._dy, self._starts64, sd, grad, near if nearest else None)
        return sd, grad, near

    def _query_xy(self, px: float | np.ndarray, py: float | np.ndarray, ppx: float | np.ndarray,
                  ppy: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_query` with the point's coordinates per edge (``px``, ``py``) and per polygon (``ppx``,
        ``ppy``): scalars for one point, arrays when each tile of a tiled set has its own."""
        ax, ay, abx, aby, by = self._columns
        t = (px - ax) * abx
        t += (py - ay) * aby
        t /= self._denom
        np.maximum(t, 0.0, out=t)  # clip(t, 0, 1)
        np.minimum(t, 1.0, out=t)
        near_x = t * abx
        near_x += ax
        near_y = t * aby
        near_y += ay
        dx = px - near_x
        dy = py - near_y
        d2 = dx * dx
        d2 += dy * dy
        # per polygon: the first edge with the smallest distance
        if self.count == 1:
            idx = np.array([int(np.argmin(d2))])
        else:
            seg_min = np.minimum.reduceat(d2, self.starts)
            first = np.where(d2 == seg_min[self._owner], self._negated_position, -len(d2))
            idx = -np.maximum.reduceat(first, self.starts)
        dist = np.sqrt(d2[idx])
        nx, ny = near_x[idx], near_y[idx]
        straddle = (ay > py) != (by > py)
        xcross = (py - ay) * abx / self._dy + ax
        crossings = np.add.reduceat((straddle & (px < xcross)).astype(int), self.starts)
        sign = np.where(crossings % 2 == 1, -1.0, 1.0)  # −1 inside
        safe = np.where(dist > 0, dist, 1.0)
        gx = (ppx - nx) / safe
        gy = (ppy - ny) / safe
        if not dist.all():  # a zero distance: the point is on that boundary, no direction
            touching = dist == 0
            gx[touching] = 0.0
            gy[touching] = 0.0
        grad = np.empty((len(idx), 2))
        np.multiply(gx, sign, out=grad[:, 0])
        np.multiply(gy, sign, out=grad[:, 1])
        return dist * sign, grad, nx, ny
