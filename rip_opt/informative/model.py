"""The planner's view of the world for one planning call (docs/concepts/models.md#workspace,
docs/concepts/informative-planning.md#the-tree).

* Obstacles for planning: the known map plus the sensed obstacles handed to the planner.
* Free space of the tree (waypoints and edges): those obstacles, plus — when
  ``objects_as_obstacles`` — the disks of every movable object at its mean ``μ_j`` (objects are
  obstacles to the robot while not held).
* Free space of the grasp point: the same without the target's own disk (the robot touches it there).
* Line of sight for the camera: the planning obstacles only (objects do not occlude, as in the
  camera model of the simulated truth).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.belief import Belief
from rip_opt.errors import PlanningError
from rip_opt.world.geometry import SightChecker
from rip_opt.world.shapes import QUAD_SEGMENTS, Obstacle
from rip_opt.world.workspace import FreeSpace, Workspace


@dataclass(frozen=True, eq=False)
class PlanningWorld:
    """Prepared geometry of one planning call."""

    tree_space: FreeSpace
    grasp_space: FreeSpace
    sight: SightChecker
    obstacle_geometries: tuple[BaseGeometry, ...]


def object_disks(belief: Belief, radii: Mapping[str, float], skip: int | None = None) -> list[BaseGeometry]:
    """Disks of radius ``ρ_j`` at the means ``μ_j`` (all objects but ``skip``)."""
    disks = []
    for j, name in enumerate(belief.names):
        if j == skip:
            continue
        x, y = belief.mean[j]
        disks.append(shapely.Point(float(x), float(y)).buffer(radii[name], quad_segs=QUAD_SEGMENTS))
    return disks


def build_world(
    workspace: Workspace,
    sensed_obstacles: Sequence[Obstacle],
    robot_radius: float,
    belief: Belief,
    radii: Mapping[str, float],
    target: int,
    objects_as_obstacles: bool,
) -> PlanningWorld:
    """The free spaces and the sight checker for planning toward object ``target``."""
    missing = [name for name in belief.names if name not in radii]
    if missing:
        raise PlanningError(f"no radius known for object(s) {missing}; pass object_radii for every object")
    geoms = tuple(o.geometry for o in (*workspace.obstacles, *sensed_obstacles))
    others = object_disks(belief, radii, skip=target) if objects_as_obstacles else []
    own = object_disks(belief, radii)[target:target + 1] if objects_as_obstacles else []
    boundary = workspace.boundary_geometry
    tree_space = FreeSpace(boundary, [*geoms, *others, *own], robot_radius)
    grasp_space = FreeSpace(boundary, [*geoms, *others], robot_radius) if objects_as_obstacles else tree_space
    return PlanningWorld(tree_space, grasp_space, SightChecker(geoms), geoms)


#: Largest number of cells of a :class:`GoalField` grid.
MAX_FIELD_CELLS = 4000


class GoalField:
    """Grid geodesic distance to the target through the tree's free space (the bias of ``f_U``).

    Cells of side ``cell``; a cell is free when its centre is.  The distance ``h`` over the 8-connected
    free cells (steps ``cell`` and ``cell·√2``) from the free cells within ``reach`` of ``goal`` (else
    from the free cells nearest to it) is the fixed point of ``h(c) = min(h(c), h(c') + w(c, c'))``,
    reached by vectorised relaxation sweeps; :meth:`values` reads ``h`` at the cell of each point
    (``inf`` off the free cells).  A heuristic only: it steers the sampling, it proves nothing.
    """

    def __init__(self, free_space: FreeSpace, goal: object, reach: float, cell: float) -> None:
        region = free_space.region
        self.cell = float(cell)
        g = np.asarray(goal, dtype=float).reshape(2)
        self.origin: np.ndarray = g
        self.shape = (0, 0)
        self.h = np.zeros((0, 0))
        if region.is_empty:
            return
        x0, y0, x1, y1 = region.bounds
        # at most MAX_FIELD_CELLS cells: large worlds get a coarser grid
        cell = self.cell = max(self.cell, math.sqrt((x1 - x0) * (y1 - y0) / MAX_FIELD_CELLS))
        self.origin = np.array([x0, y0])
        nx = max(1, int(np.ceil((x1 - x0) / cell)))
        ny = max(1, int(np.ceil((y1 - y0) / cell)))
        self.shape = (nx, ny)
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        centers = self.origin + (np.stack([ix, iy], axis=-1) + 0.5) * cell
        free = np.asarray(shapely.intersects_xy(region, centers[..., 0], centers[..., 1]), dtype=bool)
        h = np.full((nx, ny), np.inf)
        if not np.any(free):
            self.h = h
            return
        d = np.where(free, np.linalg.norm(centers - g, axis=-1), np.inf)
        goal_cells = d <= reach + cell
        if not np.any(goal_cells):
            goal_cells = d <= d.min() + 1e-9
        h[goal_cells] = 0.0
        blocked = ~free
        moves = []
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1)):
            src = (slice(max(0, -dx), nx - max(0, dx)), slice(max(0, -dy), ny - max(0, dy)))
            dst = (slice(max(0, dx), nx - max(0, -dx)), slice(max(0, dy), ny - max(0, -dy)))
            moves.append((src, dst, cell * (np.sqrt(2.0) if dx and dy else 1.0)))
        penalty = np.where(blocked, np.inf, 0.0)
        for _ in range(nx * ny):
            before = h.copy()
            for src, dst, w in moves:
                np.minimum(h[dst], h[src] + (penalty[dst] + w), out=h[dst])
            if np.array_equal(h, before):
                break
        self.h = h

    def values(self, points: object) -> np.ndarray:
        """``h`` at the cells of ``points`` ``(..., 2)`` (``inf`` outside the grid or off the free cells)."""
        p = np.asarray(points, dtype=float)
        if self.h.size == 0:
            return np.full(p.shape[:-1], np.inf)
        k = np.floor((p - self.origin) / self.cell).astype(np.int64)
        inside = (k[..., 0] >= 0) & (k[..., 0] < self.shape[0]) & (k[..., 1] >= 0) & (k[..., 1] < self.shape[1])
        out = np.full(p.shape[:-1], np.inf)
        out[inside] = self.h[k[..., 0][inside], k[..., 1][inside]]
        return out
