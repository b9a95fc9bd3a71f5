"""A simulated planar range sensor (N rays, limited range) against polygonal geometries.

Ray ``k`` leaves the robot at world angle ``ψ + θ_k`` with ``θ_k = 2πk/N``; its range is the distance
to the first crossing with any obstacle edge, or ``max_range`` when nothing is hit.  All rays and all
edges are intersected in one vectorised pass (ray ``x + t u``, segment ``a + s (b − a)``,
``0 ≤ s ≤ 1``, ``t ≥ 0``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.reactive.distance import EdgeSet


@dataclass(frozen=True)
class RangeScan:
    """``angles`` (world frame, rad), ``ranges`` (m), end ``points`` ``(N, 2)``, ``hit`` (bool) and
    ``hit_index`` (index of the geometry each ray hit, −1 for none)."""

    angles: np.ndarray
    ranges: np.ndarray
    points: np.ndarray
    hit: np.ndarray
    hit_index: np.ndarray
    max_range: float

    @property
    def hit_geometries(self) -> tuple[int, ...]:
        """Indices of the geometries at least one ray hit."""
        return tuple(int(i) for i in np.unique(self.hit_index[self.hit_index >= 0]))


def simulate_range_scan(
    pose: object, geometries: Sequence[BaseGeometry] | EdgeSet, n_rays: int, max_range: float
) -> RangeScan:
    """Range readings from ``pose = (x, y, ψ)`` against ``geometries`` (polygons or an EdgeSet)."""
    q = np.asarray(pose, dtype=float).reshape(-1)
    if q.shape != (3,) or not np.all(np.isfinite(q)):
        raise GeometryError(f"pose must be a finite (x, y, psi), got {pose!r}")
    if not (isinstance(n_rays, (int, np.integer)) and n_rays >= 1):
        raise GeometryError(f"n_rays must be a positive integer, got {n_rays!r}")
    if not (math.isfinite(max_range) and max_range > 0):
        raise GeometryError(f"max_range must be positive, got {max_range!r}")
    edges = geometries if isinstance(geometries, EdgeSet) else EdgeSet.from_geometries(list(geometries))
    angles = q[2] + 2.0 * np.pi * np.arange(n_rays) / n_rays
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    origin = q[:2]
    ranges = np.full(n_rays, float(max_range))
    hit_index = np.full(n_rays, -1, dtype=int)
    if edges.count > 0:
        e = edges.b - edges.a  # (m, 2)
        w = edges.a - origin  # (m, 2)
        # solve origin + t u = a + s e  ->  t u − s e = w
        den = u[:, None, 0] * (-e[None, :, 1]) - u[:, None, 1] * (-e[None, :, 0])  # (n, m)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[None, :, 0] * (-e[None, :, 1]) - w[None, :, 1] * (-e[None, :, 0])) / den
            s = (u[:, None, 0] * w[None, :, 1] - u[:, None, 1] * w[None, :, 0]) / den
        valid = (np.abs(den) > 1e-15) & (t >= 0) & (s >= 0) & (s <= 1) & (t <= max_range)
        t = np.where(valid, t, np.inf)
        best = np.argmin(t, axis=1)
        tb = t[np.arange(n_rays), best]
        got = np.isfinite(tb)
        ranges[got] = tb[got]
        owner = np.searchsorted(edges.starts, best, side="right") - 1
        hit_index[got] = owner[got]
    points = origin + ranges[:, None] * u
    return RangeScan(angles, ranges, points, hit_index >= 0, hit_index, float(max_range))
