"""The local free space LF in the model space and the projections the laws need
(docs/concepts/reactive-control.md#unicycle-law).

Arslan & Koditschek's sensor-based cell: for the model position ``y`` and each sensed obstacle
(already dilated into the robot's free-space obstacle) with nearest point ``qⱼ``, keep the half-plane
``(z − (y + qⱼ)/2)·(y − qⱼ) ≥ 0`` (cut halfway to the obstacle), and intersect with the disk
``B(y, R/2)`` (half the sensing range; represented by an inscribed regular polygon, so LF is never
larger than the exact cell).  LF is convex and contains ``y`` in its interior whenever every
clearance is positive.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from rip_opt.reactive.convex import line_interval, project_point, row_norms
from rip_opt.reactive.kernels import KERNELS


@functools.cache
def _unit_polygon(sides: int) -> np.ndarray:
    """Vertices ``(cos θ_k, sin θ_k)``, ``θ_k = 2πk/sides`` (read-only, shared)."""
    ang = 2.0 * np.pi * np.arange(sides) / sides
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    unit.setflags(write=False)
    return unit


def local_free_space(y: np.ndarray, nearest: np.ndarray, sensing_range: float, sides: int) -> np.ndarray:
    """LF as CCW vertices ``(m, 2)``; empty ``(0, 2)`` when ``y`` touches an obstacle.

    The cuts are applied nearest obstacle first; each is the Sutherland–Hodgman clip of
    :func:`~rip_opt.reactive.convex.clip_halfplane` with the same arithmetic (the side values
    ``s_k = (v_k − p)·n`` by the same matrix product), the vertex sequence built on plain float
    lists (the cell has a few dozen vertices: numpy's per-call cost would dominate).
    """
    kernels = KERNELS
    q = np.asarray(nearest, dtype=float).reshape(-1, 2)
    if kernels is not None:  # the same floats by the compiled loop (rip_opt.reactive.kernels)
        unit = _unit_polygon(int(sides))
        cell, dist = np.empty(unit.shape), np.empty(q.shape[0])
        mids, units = np.empty(q.shape), np.empty(q.shape)
        kernels.cell_and_cuts(float(y[0]), float(y[1]), 0.5 * sensing_range, unit, np.ascontiguousarray(q), cell,
                              dist, mids, units)
    else:
        cell = y + 0.5 * sensing_range * _unit_polygon(int(sides))
        gap = y - q
        dist = row_norms(gap)
    dl = dist.tolist()
    if not dl or min(dl) <= 1e-12:
        return np.empty((0, 2)) if dl else cell
    if kernels is None:
        mids = 0.5 * (y + q)  # per row the same floats as 0.5 * (y + q[k]) and gap[k] / dist[k]
        units = gap / dist[:, None]
    for k in dist.argsort().tolist():  # np.argsort's order (the same default sort) without its wrapper
        if dl[k] >= sensing_range:
            break  # sorted: every later obstacle is beyond the range too
        if kernels is None:
            cell = _clip(cell, (cell - mids[k]).dot(units[k]).tolist())
        else:  # the same clip by the compiled loop (rip_opt.reactive.kernels)
            clipped = np.empty((2 * len(cell), 2))
            cell = clipped[:kernels.clip_convex(cell, (cell - mids[k]).dot(units[k]), clipped)]
        if len(cell) == 0:
            break
    return cell


def _clip(vertices: np.ndarray, s: list[float]) -> np.ndarray:
    """Clip of the convex polygon ``vertices`` given its side values ``s_k = n·(v_k − p)`` by ``s ≥ 0``.

    Edge ``k → k+1`` emits ``v_k`` when ``s_k ≥ 0`` and then the crossing ``v_k + t (v_{k+1} − v_k)``,
    ``t = s_k / (s_k − s_{k+1})``, when the signs differ; empty ``(0, 2)`` when fewer than three remain.
    """
    if min(s) >= 0:
        return vertices
    if max(s) <= 0:
        return np.empty((0, 2))
    v = vertices.tolist()
    m = len(v)
    out: list[list[float]] = []
    for k in range(m):
        j = k + 1 if k + 1 < m else 0
        sk, sj = s[k], s[j]
        keep = sk >= 0
        if keep:
            out.append(v[k])
        if keep != (sj >= 0):
            t = sk / (sk - sj)
            (xk, yk), (xj, yj) = v[k], v[j]
            out.append([xk + t * (xj - xk), yk + t * (yj - yk)])
    if len(out) < 3:
        return np.empty((0, 2))
    return np.array(out)


def project_on_segment_along(lf: np.ndarray, y: np.ndarray, direction: np.ndarray, goal: np.ndarray,
                             normals: np.ndarray | None = None) -> np.ndarray:
    """Projection of ``goal`` on ``LF ∩ {y + t·direction}`` (``direction`` a unit vector); ``normals``:
    LF's inward normals when the caller already has them."""
    lo, hi = line_interval(lf, y, direction, normals)
    t = float(np.clip(direction.dot(goal - y), lo, hi))
    return y + t * direction


def project_on_lf(lf: np.ndarray, goal: np.ndarray, normals: np.ndarray | None = None) -> np.ndarray:
    """``Π_LF(goal)``: :func:`~rip_opt.reactive.convex.project_point`'s floats, by :class:`ConvexCell` (its plain-
    float loops, or the compiled ones) unless the caller brings its own ``normals``."""
    if normals is not None:
        return project_point(lf, goal, normals)
    return ConvexCell(lf).project(np.asarray(goal, dtype=float))


class ConvexCell:
    """A small convex polygon (CCW) for the unicycle law's three projections.

    :meth:`line_interval`, :meth:`along` and :meth:`project` are
    :func:`~rip_opt.reactive.convex.line_interval`, :func:`project_on_segment_along` and
    :func:`~rip_opt.reactive.convex.project_point` with the same arithmetic: numpy's products where
    those use a matrix or vector product (its rounding may differ from plain floats), the per-edge
    sums and the selections in plain floats (LF has a few dozen vertices: numpy's per-call cost would
    dominate).  The normals are :func:`~rip_opt.reactive.convex.inward_normals`' floats, computed once.
    Where the compiled loops are built (:mod:`rip_opt.reactive.kernels`) the normals, the chord's bounds and
    the projection run there, with the same floats; the matrix products stay in numpy.
    """

    __slots__ = ("_kernels", "_origin", "_sides", "_vertices", "normals", "nx", "ny", "xs", "ys")

    def __init__(self, vertices: np.ndarray) -> None:
        self._kernels = KERNELS
        if self._kernels is not None:  # the same floats by the compiled loops (rip_opt.reactive.kernels)
            self._vertices = np.ascontiguousarray(vertices, dtype=float)
            self.normals = np.empty(self._vertices.shape)
            self._kernels.cell_normals(self._vertices, self.normals)
            return
        xs: list[float] = vertices[:, 0].tolist()
        ys: list[float] = vertices[:, 1].tolist()
        nx: list[float] = []
        ny: list[float] = []
        m = len(xs)
        for k in range(m):  # inward_normals' arithmetic on plain floats: n = (−t_y, t_x) / ‖t‖
            j = k + 1 if k + 1 < m else 0
            tx, ty = xs[j] - xs[k], ys[j] - ys[k]
            length = math.sqrt(ty * ty + tx * tx)
            length = length if length > 0 else 1.0
            nx.append(-ty / length)
            ny.append(tx / length)
        self.xs, self.ys, self.nx, self.ny = xs, ys, nx, ny
        self._origin: tuple[float, float] | None = None
        self._sides: list[float] = []
        self.normals = np.ascontiguousarray(np.array([nx, ny]).T)  # C order: the matrix products round as before

    def line_interval(self, origin: np.ndarray, direction: np.ndarray) -> tuple[float, float]:
        """``[t−, t+]`` with ``o + t d`` inside (``o`` inside): ``s_k = (o − v_k)·n_k ≥ 0``, each edge with
        ``r_k = n_k·d < 0`` bounds ``t ≤ s_k/−r_k``, each with ``r_k > 0`` bounds ``t ≥ −s_k/r_k``."""
        ox, oy = origin.tolist()
        if self._kernels is not None:
            return self._kernels.cell_interval(self._vertices, self.normals, ox, oy, self.normals.dot(direction))
        if self._origin != (ox, oy):  # the s_k of an origin are kept for the next chord from it
            self._origin = (ox, oy)
            self._sides = [(ox - x) * nx + (oy - y) * ny for x, y, nx, ny in zip(self.xs, self.ys, self.nx, self.ny,
                                                                                 strict=True)]
        lo, hi = -math.inf, math.inf
        rates = self.normals.dot(direction).tolist()
        for side, rate in zip(self._sides, rates, strict=True):
            if rate < -1e-15:
                hi = min(hi, side / -rate)
            elif rate > 1e-15:
                lo = max(lo, -side / rate)
        return min(lo, 0.0), max(hi, 0.0)

    def along(self, origin: np.ndarray, direction: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Projection of ``goal`` on the cell's chord ``{o + t d}`` (``d`` a unit vector)."""
        lo, hi = self.line_interval(origin, direction)
        t = min(max(float(direction.dot(goal - origin)), lo), hi)
        return origin + t * direction

    def project(self, q: np.ndarray) -> np.ndarray:
        """Euclidean projection of ``q`` on the cell (``q`` itself when inside): the nearest of the
        per-edge nearest points ``a + clip((q − a)·(b − a)/‖b − a‖², 0, 1) (b − a)`` (first on ties)."""
        qx, qy = q.tolist()
        if self._kernels is not None:
            nearest = self._kernels.cell_project(self._vertices, self.normals, qx, qy)
            return q.copy() if nearest is None else np.array(nearest)
        xs, ys = self.xs, self.ys
        if all((qx - x) * nx + (qy - y) * ny >= 0 for x, y, nx, ny in zip(xs, ys, self.nx, self.ny, strict=True)):
            return q.copy()
        m = len(xs)
        best, bx, by = math.inf, qx, qy
        for k in range(m):
            j = k + 1 if k + 1 < m else 0
            ex, ey = xs[j] - xs[k], ys[j] - ys[k]
            denom = ex * ex + ey * ey
            t = ((qx - xs[k]) * ex + (qy - ys[k]) * ey) / (denom if denom > 0 else 1.0)
            t = min(max(t, 0.0), 1.0)
            cx, cy = xs[k] + t * ex, ys[k] + t * ey
            d2 = (cx - qx) * (cx - qx) + (cy - qy) * (cy - qy)
            if d2 < best:
                best, bx, by = d2, cx, cy
        return np.array([bx, by])
