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

from rip_opt.reactive.convex import clip_halfplane, line_interval, project_point


@functools.cache
def _unit_polygon(sides: int) -> np.ndarray:
    """Vertices ``(cos θ_k, sin θ_k)``, ``θ_k = 2πk/sides`` (read-only, shared)."""
    ang = 2.0 * np.pi * np.arange(sides) / sides
    unit = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    unit.setflags(write=False)
    return unit


def local_free_space(y: np.ndarray, nearest: np.ndarray, sensing_range: float, sides: int) -> np.ndarray:
    """LF as CCW vertices ``(m, 2)``; empty ``(0, 2)`` when ``y`` touches an obstacle."""
    cell = y + 0.5 * sensing_range * _unit_polygon(int(sides))
    q = np.asarray(nearest, dtype=float).reshape(-1, 2)
    gap = y - q
    dist = np.linalg.norm(gap, axis=1)
    if np.any(dist <= 1e-12):
        return np.empty((0, 2))
    for k in np.argsort(dist):
        if dist[k] >= sensing_range:
            continue
        cell = clip_halfplane(cell, 0.5 * (y + q[k]), gap[k] / dist[k])
        if len(cell) == 0:
            break
    return cell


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
