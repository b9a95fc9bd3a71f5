"""Vectorised signed distance from one point to many polygons (the control loop's hot path).

The polygons' edges are stacked once into one array; a query computes the distance to every edge in
one numpy pass, reduces per polygon, and decides inside/outside by the crossing number.  Signed
distance is negative inside, its gradient is the unit vector away from the nearest boundary point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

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
    """Edges of ``k`` polygons stacked: starts ``a``, ends ``b``, and where each polygon begins."""

    a: np.ndarray
    b: np.ndarray
    starts: np.ndarray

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
        """Signed distances ``(k,)``, gradients ``(k, 2)`` and nearest boundary points ``(k, 2)``."""
        if self.count == 0:
            return np.empty(0), np.empty((0, 2)), np.empty((0, 2))
        p = np.asarray(point, dtype=float)
        ab = self.b - self.a
        ap = p - self.a
        denom = np.einsum("ij,ij->i", ab, ab)
        t = np.clip(np.einsum("ij,ij->i", ap, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
        near = self.a + t[:, None] * ab
        diff = p - near
        d2 = np.einsum("ij,ij->i", diff, diff)
        # per polygon: the edge with the smallest distance
        idx = np.empty(self.count, dtype=int)
        ends = np.append(self.starts[1:], len(d2))
        for k in range(self.count):
            s, e = self.starts[k], ends[k]
            idx[k] = s + int(np.argmin(d2[s:e]))
        dist = np.sqrt(d2[idx])
        nearest = near[idx]
        ay, by = self.a[:, 1], self.b[:, 1]
        straddle = (ay > p[1]) != (by > p[1])
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = self.a[:, 0] + (p[1] - ay) * ab[:, 0] / np.where(ab[:, 1] != 0, ab[:, 1], 1.0)
        crossings = np.add.reduceat((straddle & (p[0] < xcross)).astype(int), self.starts)
        inside = crossings % 2 == 1
        safe = np.where(dist > 0, dist, 1.0)
        grad = (p - nearest) / safe[:, None]
        grad[dist == 0] = 0.0
        sd = np.where(inside, -dist, dist)
        grad = np.where(inside[:, None], -grad, grad)
        return sd, grad, nearest
