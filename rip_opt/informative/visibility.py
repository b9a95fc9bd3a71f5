"""The line-of-sight region of one object mean, as a polygon (docs/concepts/models.md#camera,
docs/concepts/informative-planning.md#refinement).

The camera sees object ``i`` from ``x`` only if the closed segment ``x → μ_i`` meets no obstacle
(:class:`rip_opt.world.geometry.SightChecker`).  For an obstacle ``O`` with ``μ ∉ O`` the set of
positions it hides ``μ`` from, its *shadow*, is

    shadow(O) = O ∪ ⋃_{edges [a, b] of ∂O} { μ + t (p − μ) : p ∈ [a, b], t ≥ 1 },

because the segment ``μ → x`` meets ``O`` iff ``x ∈ O`` or it crosses an edge of ``∂O``, and it crosses
``[a, b]`` iff ``x`` lies behind that edge as seen from ``μ``.  The first edge such a segment crosses is
one that faces ``μ`` (its outward normal points toward ``μ``: the segment enters ``O`` there), and
everything behind a back-facing edge is also behind that first edge, so only the edges facing ``μ`` are
used.  Each "behind the edge" set is cut to quadrilaterals whose far corners lie ``reach`` plus the
obstacle's diameter beyond the edge's points along the rays from ``μ``; an edge that subtends more than
60° at ``μ`` is first split at equal angles, so every point behind any edge within ``reach · cos 30°``
of it is covered.  The visible (line-of-sight) region is the complement of the union of the shadows.
The sensing range is not part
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


def _signed_area(ring: np.ndarray) -> float:
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def _rings(geometry: BaseGeometry) -> list[np.ndarray]:
    """Coordinates of every ring (exterior and holes) of the polygons in ``geometry``, oriented so that the
    polygon's interior lies on the left of every edge (exteriors counter-clockwise, holes clockwise)."""
    rings: list[np.ndarray] = []
    for part in getattr(geometry, "geoms", [geometry]):
        if isinstance(part, Polygon):
            ext = np.asarray(part.exterior.coords)
            rings.append(ext if _signed_area(ext) >= 0 else ext[::-1])
            for hole in part.interiors:
                h = np.asarray(hole.coords)
                rings.append(h if _signed_area(h) <= 0 else h[::-1])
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
    # split points at equal angles as seen from the mean (equal lengths along the edge would not bound the
    # angle a piece subtends when the edge passes close to the mean)
    e = b - a
    start = math.atan2(da[1], da[0])
    turn = 1.0 if da[0] * db[1] - da[1] * db[0] >= 0 else -1.0
    cuts = [a]
    for j in range(1, pieces):
        phi = start + turn * angle * j / pieces
        u = np.array([math.cos(phi), math.sin(phi)])
        den = e[0] * u[1] - e[1] * u[0]
        t = -(da[0] * u[1] - da[1] * u[0]) / den if den != 0.0 else j / pieces
        cuts.append(a + min(1.0, max(0.0, t)) * e)
    cuts.append(b)
    quads = []
    for j in range(pieces):
        p = cuts[j]
        q = cuts[j + 1]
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
        x0, y0, x1, y1 = geometry.bounds
        deep = reach + math.hypot(x1 - x0, y1 - y0)
        for ring in _rings(geometry):
            for a, b in itertools.pairwise(ring):
                # only edges that face the mean: the segment from μ into the obstacle first crosses one of them
                if (b[1] - a[1]) * (mu[0] - a[0]) - (b[0] - a[0]) * (mu[1] - a[1]) <= 0.0:
                    continue
                parts.extend(_edge_quads(mu, np.asarray(a, dtype=float), np.asarray(b, dtype=float), deep))
    return union_of(parts)
