"""The world's trace recorder: sampled poses and true object positions with exact clearance bookkeeping.

Every recorded sample (the start pose included) is checked against the true geometry: the robot disk
``B(x, r)`` and, while an object is held, its disk ``B(c_i, ρ_i)``, against the workspace boundary, every
true obstacle (known and unknown) and every object not held:

    clearance_∂Ω = ±dist(c, ∂Ω) − R,   clearance_j = sd(c, O_j) − R,   clearance_k = ‖c − c_k‖ − R − ρ_k.

The minimum per obstacle name is kept; the first sample whose clearance is below ``−COLLISION_TOLERANCE``
is the mission's :class:`~rip_opt.sim.result.Collision` (where and when).

Every sample is checked against every obstacle; what is saved is shapely's work on the ones far away.
Each clearance above is 1-Lipschitz in the centre ``c`` (a signed distance minus a constant), so with
``v₀`` the exact value at an earlier sample ``c₀`` of the same body,

    clearance(c) ≥ v₀ − ‖c − c₀‖.

When that bound exceeds the minimum kept for the obstacle by ``BOUND_SLACK`` (far above the rounding of
the distances), the exact value cannot lower the minimum nor be a collision, so shapely is not asked
for it; otherwise (and always for the movable objects, two subtractions each) it is computed exactly
and becomes the new ``v₀, c₀``.  The minima and the collision are those of the exhaustive check.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.sim.result import Collision
from rip_opt.world.geometry import boundary_clearance, obstacle_clearances

COLLISION_TOLERANCE = 1e-9
"""Clearances above ``−COLLISION_TOLERANCE`` (m) count as contact, not collision (floating-point rounding)."""
BOUND_SLACK = 1e-9
"""Margin (m) by which the Lipschitz bound must clear the kept minimum before an exact distance is skipped."""


class TraceRecorder:
    """Collects the samples and the clearance table of one run (owned by one world, not shared)."""

    def __init__(self, object_names: Sequence[str], object_radii: np.ndarray, robot_radius: float,
                 boundary: BaseGeometry, obstacle_names: Sequence[str],
                 obstacle_geometries: Sequence[BaseGeometry]) -> None:
        self.object_names = tuple(object_names)
        self.radii = np.asarray(object_radii, dtype=float)
        self.robot_radius = float(robot_radius)
        self._boundary = boundary
        self._obstacle_names = list(obstacle_names)
        self._obstacle_geoms = list(obstacle_geometries)
        self._geoms = np.empty(len(self._obstacle_geoms), dtype=object)
        self._geoms[:] = self._obstacle_geoms
        self._exterior = boundary.exterior
        shapely.prepare(boundary)
        self._names = ("boundary", *self._obstacle_names)
        # per body: for the boundary and each obstacle, the centre and exact clearance last computed
        self._anchors: dict[str, tuple[list[float], list[float], list[float]]] = {}
        self.min_clearance: dict[str, float] = {}
        self.collision: Collision | None = None
        self._t: list[float] = []
        self._pose: list[np.ndarray] = []
        self._hold: list[int] = []
        self._obj: list[np.ndarray] = []

    # ------------------------------------------------------------------ samples
    def record(self, time: float, pose: np.ndarray, holding: int | None,
               object_positions: np.ndarray) -> Collision | None:
        """Append one sample and check its clearance; returns the collision if this sample is the first."""
        self._t.append(time)
        self._pose.append(np.array(pose, dtype=float))
        self._hold.append(-1 if holding is None else holding)
        self._obj.append(np.array(object_positions, dtype=float))
        return self._check(time, pose, holding, object_positions)

    # ------------------------------------------------------------------ clearance
    def _check(self, time: float, pose: np.ndarray, holding: int | None,
               positions: np.ndarray) -> Collision | None:
        px, py = float(pose[0]), float(pose[1])
        bodies = [("robot", px, py, self.robot_radius)]
        xy = positions.tolist()
        if holding is not None:
            bodies.append((self.object_names[holding], xy[holding][0], xy[holding][1], float(self.radii[holding])))
        radii = self.radii.tolist()
        first: Collision | None = None
        minimum = self.min_clearance
        for body, cx, cy, radius in bodies:
            values = self._static_clearances(body, cx, cy, radius)
            for j, name in enumerate(self.object_names):
                if j != holding:
                    values.append((name, math.hypot(xy[j][0] - cx, xy[j][1] - cy) - radii[j] - radius))
            for name, value in values:
                if value < minimum.get(name, math.inf):
                    minimum[name] = value
                if value < -COLLISION_TOLERANCE and self.collision is None and first is None:
                    first = Collision(float(time), body, name, value, (cx, cy))
        if first is not None:
            self.collision = first
        return first

    def _static_clearances(self, body: str, cx: float, cy: float, radius: float) -> list[tuple[str, float]]:
        """Exact clearances of ``B((cx, cy), radius)`` to the boundary and the obstacles (in that order) for
        those whose Lipschitz bound (module docstring) does not rule out a new minimum; the others are
        left out, as they change nothing.  The anchors are plain floats (a few dozen names at most:
        numpy's per-call cost would dominate)."""
        anchors = self._anchors.get(body)
        names = self._names
        if anchors is None:  # first sample of this body: everything exactly
            need = list(range(len(names)))
            anchors = self._anchors[body] = ([0.0] * len(names), [0.0] * len(names), [0.0] * len(names))
        else:
            ax, ay, av = anchors
            minimum = self.min_clearance
            need = [k for k, name in enumerate(names)
                    if av[k] - math.hypot(cx - ax[k], cy - ay[k]) < minimum.get(name, math.inf) + BOUND_SLACK]
            if not need:
                return []
        point = shapely.points(np.array([cx, cy]))  # one array: a quarter of the two scalars' argument handling
        out: list[tuple[str, float]] = []
        if need[0] == 0:
            out.append(("boundary", boundary_clearance(point, radius, self._boundary, self._exterior)))
        index = [k - 1 for k in need if k > 0]
        if index:
            values = obstacle_clearances(point, radius, self._geoms[index]).tolist()
            out.extend(zip((self._obstacle_names[k] for k in index), values, strict=True))
        ax, ay, av = anchors
        for k, (_name, value) in zip(need, out, strict=True):
            ax[k], ay[k], av[k] = cx, cy, value
        return out

    # ------------------------------------------------------------------ the samples
    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``times (T,)``, ``poses (T, 3)``, ``holding (T,)`` (object index or −1), ``object_positions (T, N, 2)``."""
        n = len(self.object_names)
        return (np.array(self._t), np.array(self._pose).reshape(-1, 3), np.array(self._hold, dtype=int),
                np.array(self._obj).reshape(-1, n, 2))
