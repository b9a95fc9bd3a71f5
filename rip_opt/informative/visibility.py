"""The line-of-sight region of one object mean, as a polygon (DESIGN §3, §6).

The camera sees object ``i`` from ``x`` only if the closed segment ``x → μ_i`` meets no obstacle
(:class:`rip_opt.world.geometry.SightChecker`).  For an obstacle ``O`` with ``μ ∉ O`` the set of
positions it hides ``μ`` from, its *shadow*, is

    shadow(O) = O ∪ ⋃_{edges [a, b] of ∂O} { μ + t (p − μ) : p ∈ [a, b], t ≥ 1 },

because the segment ``μ → x`` meets ``O`` iff ``x ∈ O`` or it crosses an edge of ``∂O``, and it crosses
``[a, b]`` iff ``x`` lies behind that edge as seen from ``μ``.  Each "behind the edge" set is cut to a
quadrilateral whose far corners lie ``reach`` beyond the edge's ends along the rays from ``μ``; edges
that subtend more than 60° at ``μ`` are split first, so every point behind an edge within
``reach · cos 30°`` of it is covered.  The visible
(line-of-sight) region is the complement of the union of the shadows.  The sensing range is not part
of this region: the refinement models it with its smooth range factor.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.world.geometry import union_of

#: Largest angle (rad) one shadow quadrilateral subtends at the mean.
_MAX_SUBTENDED = math.pi / 3.0


def _rings(geometry: BaseGeometry) -> list[np.ndarray]:
    """Coordinates of every ring (exterior and holes) of the polygons in ``geometry``."""
    rings: list[np.ndarray] = []
    for part in getattr(geometry, "geoms", [geometry]):
        if isinstance(part, Polygon):
            rings.append(np.asarray(part.exterior.coords))
            rings.extend(np.asarray(hole.coords) for hole in part.interiors)
        elif not part.is_empty:
            rings.extend(_rings(part))
    return rings


def _edge_quads(mean: np.ndarray, a: np.ndarray, b: np.ndarray, reach: float) -> list[Polygon]:
    """Quadrilaterals covering the shadow of edge ``[a, b]`` seen from ``mean``, ``reach`` deep."""
    da, db = a - mean, b - mean
    na, nb = float(np.hypot(*da)), float(np.hypot(*db))
    if na <= 0.0 or nb <= 0.0:
        return []
    angle = math.acos(max(-1.0, min(1.0, float(da @ db) / (na * nb))))
    pieces = max(1, math.ceil(angle / _MAX_SUBTENDED))
    quads = []
    for j in range(pieces):
        p = a + (b - a) * (j / pieces)
        q = a + (b - a) * ((j + 1) / pieces)
        dp, dq = p - mean, q - mean
        lp, lq = float(np.hypot(*dp)), float(np.hypot(*dq))
        if lp <= 0.0 or lq <= 0.0:
            continue
        far_p = mean + dp * ((lp + reach) / lp)
        far_q = mean + dq * ((lq + reach) / lq)
        quad = Polygon([p, q, far_q, far_p])
        if not quad.is_valid:
            quad = quad.buffer(0)
        if quad.area > 0.0:
            quads.append(quad)
    return quads


def shadow_region(mean: object, obstacles: Sequence[BaseGeometry], reach: float) -> BaseGeometry | None:
    """Union of the shadows (module docstring) of ``obstacles`` seen from ``mean``, ``reach`` deep.

    Returns ``None`` when ``mean`` lies inside an obstacle (then no position sees it), and an empty
    geometry when there are no obstacles.
    """
    mu = np.asarray(mean, dtype=float).reshape(-1)
    if mu.shape != (2,) or not np.all(np.isfinite(mu)):
        raise GeometryError(f"mean must be a finite (x, y), got {mean!r}")
    if not (math.isfinite(reach) and reach > 0):
        raise GeometryError(f"reach must be positive and finite, got {reach}")
    point = shapely.Point(float(mu[0]), float(mu[1]))
    parts: list[BaseGeometry] = []
    for geometry in obstacles:
        if geometry.is_empty:
            continue
        if geometry.covers(point):
            return None
        parts.append(geometry)
        for ring in _rings(geometry):
            for a, b in itertools.pairwise(ring):
                parts.extend(_edge_quads(mu, np.asarray(a, dtype=float), np.asarray(b, dtype=float), reach))
    return union_of(parts)
