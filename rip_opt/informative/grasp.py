"""The grasp point ``x*`` (docs/concepts/informative-planning.md#grasp-point, paper §V-A).

``x*`` is the collision-free point of the circle ``∂B(μ_i, r + ρ_i)`` nearest to a reference point
(the last waypoint): the radial projection ``μ_i + (r + ρ_i)(w − μ_i)/‖w − μ_i‖`` when it is free,
otherwise the nearest free one among ``n`` points evenly spaced on the circle (angular resolution
``2π/n``).  ``None`` when no sampled point is free.
"""

from __future__ import annotations

import numpy as np

from rip_opt.world.workspace import FreeSpace


class GraspCircle:
    """The free points of the grasp circle of one object, sampled once and queried many times."""

    def __init__(self, center: np.ndarray, radius: float, free_space: FreeSpace, samples: int = 720) -> None:
        self.center = np.asarray(center, dtype=float).reshape(2)
        self.radius = float(radius)
        self._free_space = free_space
        angles = 2.0 * np.pi * np.arange(samples) / samples
        pts = self.center + self.radius * np.column_stack([np.cos(angles), np.sin(angles)])
        self.free_points = pts[free_space.contains(pts)]

    @property
    def has_free_point(self) -> bool:
        return bool(self.free_points.shape[0] > 0)

    def nearest(self, reference: np.ndarray) -> np.ndarray | None:
        """The free circle point nearest to ``reference`` (exact projection when it is free)."""
        ref = np.asarray(reference, dtype=float).reshape(2)
        offset = ref - self.center
        norm = float(np.hypot(offset[0], offset[1]))
        if norm > 0.0:
            projection = self.center + self.radius * offset / norm
            if bool(self._free_space.contains(projection[None, :])[0]):
                return projection
        if not self.has_free_point:
            return None
        k = int(np.argmin(np.sum((self.free_points - ref) ** 2, axis=1)))
        return np.array(self.free_points[k])

    def nearest_each(self, references: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`nearest` for each of ``references`` ``(n, 2)`` at once: the points ``(n, 2)`` and a bool
        ``(n,)`` that is false where :meth:`nearest` gives None (those rows of the points are meaningless)."""
        ref = np.asarray(references, dtype=float).reshape(-1, 2)
        offset = ref - self.center
        norm = np.hypot(offset[:, 0], offset[:, 1])
        out = np.zeros_like(ref)
        exact = norm > 0.0
        if np.any(exact):
            projection = self.center + self.radius * offset[exact] / norm[exact, None]
            free = self._free_space.contains(projection)
            rows = np.flatnonzero(exact)[free]
            out[rows] = projection[free]
            exact[np.flatnonzero(exact)[~free]] = False
        if not self.has_free_point:
            return out, exact
        rest = np.flatnonzero(~exact)
        if rest.size:
            d2 = np.sum((self.free_points[None, :, :] - ref[rest, None, :]) ** 2, axis=2)
            out[rest] = self.free_points[np.argmin(d2, axis=1)]
        return out, np.ones(ref.shape[0], dtype=bool)

    def nearest_many(self, references: np.ndarray) -> np.ndarray | None:
        """Nearest free sampled circle point for each of ``references`` ``(n, 2)`` (no exact projection)."""
        if not self.has_free_point:
            return None
        d2 = np.sum((references[:, None, :] - self.free_points[None, :, :]) ** 2, axis=2)
        return self.free_points[np.argmin(d2, axis=1)]


def grasp_point(
    center: object, contact_radius: float, reference: object, free_space: FreeSpace, samples: int = 720
) -> np.ndarray | None:
    """``x*``: the free point of ``∂B(center, contact_radius)`` nearest to ``reference`` (module docstring)."""
    return GraspCircle(np.asarray(center, dtype=float), contact_radius, free_space, samples).nearest(
        np.asarray(reference, dtype=float))
