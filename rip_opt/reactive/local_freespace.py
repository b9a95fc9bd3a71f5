"""The local free space LF in the model space and the projections the laws need (DESIGN §7).

Arslan & Koditschek's sensor-based cell: for the model position ``y`` and each sensed obstacle
(already dilated into the robot's free-space obstacle) with nearest point ``qⱼ``, keep the half-plane
``(z − (y + qⱼ)/2)·(y − qⱼ) ≥ 0`` (cut halfway to the obstacle), and intersect with the disk
``B(y, R/2)`` (half the sensing range; represented by an inscribed regular polygon, so LF is never
larger than the exact cell).  LF is convex and contains ``y`` in its interior whenever every
clearance is positive.
"""

from __future__ import annotations

import functools

import numpy as np

from rip_opt.reactive.convex import line_interval, project_point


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
    :func:`~rip_opt.reactive.convex.clip_halfplane` (same sequence of vertices and crossings), done
    on plain float lists (the cell has a few dozen vertices: numpy's per-call cost would dominate).
    """
    cell = y + 0.5 * sensing_range * _unit_polygon(int(sides))
    q = np.asarray(nearest, dtype=float).reshape(-1, 2)
    gap = y - q
    dist = np.sqrt(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1])
    if len(dist) and float(dist.min()) <= 1e-12:
        return np.empty((0, 2))
    dl, gl, ql = dist.tolist(), gap.tolist(), q.tolist()
    yx, yy = float(y[0]), float(y[1])
    xs, ys = cell[:, 0].tolist(), cell[:, 1].tolist()
    clipped = False
    for k in np.argsort(dist).tolist():
        d = dl[k]
        if d >= sensing_range:
            break  # sorted: no nearer obstacle is left
        (gx, gy), (qx, qy) = gl[k], ql[k]
        xs, ys = _clip(xs, ys, 0.5 * (yx + qx), 0.5 * (yy + qy), gx / d, gy / d)
        clipped = True
        if not xs:
            return np.empty((0, 2))
    if not clipped:
        return cell
    out = np.empty((len(xs), 2))
    out[:, 0] = xs
    out[:, 1] = ys
    return out


def _clip(xs: list[float], ys: list[float], px: float, py: float, nx: float,
          ny: float) -> tuple[list[float], list[float]]:
    """Clip of the convex polygon ``(xs, ys)`` by ``{z : n·(z − p) ≥ 0}`` (``[], []`` when nothing is left).

    With ``s_k = n·(v_k − p)``: edge ``k → k+1`` emits ``v_k`` when ``s_k ≥ 0`` and then the crossing
    ``v_k + t (v_{k+1} − v_k)``, ``t = s_k / (s_k − s_{k+1})``, when the signs differ.
    """
    s = [(x - px) * nx + (y - py) * ny for x, y in zip(xs, ys, strict=True)]
    if min(s) >= 0:
        return xs, ys
    if max(s) <= 0:
        return [], []
    m = len(xs)
    out_x: list[float] = []
    out_y: list[float] = []
    for k in range(m):
        j = k + 1 if k + 1 < m else 0
        sk, sj = s[k], s[j]
        keep = sk >= 0
        if keep:
            out_x.append(xs[k])
            out_y.append(ys[k])
        if keep != (sj >= 0):
            t = sk / (sk - sj)
            out_x.append(xs[k] + t * (xs[j] - xs[k]))
            out_y.append(ys[k] + t * (ys[j] - ys[k]))
    if len(out_x) < 3:
        return [], []
    return out_x, out_y


def project_on_segment_along(lf: np.ndarray, y: np.ndarray, direction: np.ndarray, goal: np.ndarray,
                             normals: np.ndarray | None = None) -> np.ndarray:
    """Projection of ``goal`` on ``LF ∩ {y + t·direction}`` (``direction`` a unit vector); ``normals``:
    LF's inward normals when the caller already has them."""
    lo, hi = line_interval(lf, y, direction, normals)
    t = float(np.clip(direction @ (goal - y), lo, hi))
    return y + t * direction


def project_on_lf(lf: np.ndarray, goal: np.ndarray, normals: np.ndarray | None = None) -> np.ndarray:
    """``Π_LF(goal)``."""
    return project_point(lf, goal, normals)
