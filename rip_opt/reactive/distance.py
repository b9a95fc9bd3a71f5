"""Vectorised signed distance from one point to many polygons (the control loop's hot path).

The polygons' edges are stacked once into one array; a query computes the distance to every edge in
one numpy pass, reduces per polygon, and decides inside/outside by the crossing number.  Signed
distance is negative inside, its gradient is the unit vector away from the nearest boundary point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError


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
        if self.count == 0:
            return np.empty(0), np.empty((0, 2)), np.empty((0, 2))
        p = np.asarray(point, dtype=float)
        ab = self._ab
        ap = p - self.a
        t = np.clip(np.einsum("ij,ij->i", ap, ab) / self._denom, 0.0, 1.0)
        near = self.a + t[:, None] * ab
        diff = p - near
        d2 = np.einsum("ij,ij->i", diff, diff)
        # per polygon: the first edge with the smallest distance
        if self.count == 1:
            idx = np.array([int(np.argmin(d2))])
        else:
            seg_min = np.minimum.reduceat(d2, self.starts)
            first = np.where(d2 == seg_min[self._owner], -self._position, -len(d2))
            idx = -np.maximum.reduceat(first, self.starts)
        dist = np.sqrt(d2[idx])
        nearest = near[idx]
        ay, by = self.a[:, 1], self.b[:, 1]
        straddle = (ay > p[1]) != (by > p[1])
        xcross = self.a[:, 0] + (p[1] - ay) * ab[:, 0] / self._dy
        crossings = np.add.reduceat((straddle & (p[0] < xcross)).astype(int), self.starts)
        inside = crossings % 2 == 1
        safe = np.where(dist > 0, dist, 1.0)
        grad = (p - nearest) / safe[:, None]
        grad[dist == 0] = 0.0
        sd = np.where(inside, -dist, dist)
        grad = np.where(inside[:, None], -grad, grad)
        return sd, grad, nearest
