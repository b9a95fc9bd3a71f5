"""The workspace Ω and the free space of a disk-shaped robot (docs/concepts/models.md#workspace).

Free space for a robot of radius ``r`` is ``F = {x : B(x, r) ⊆ Ω, B(x, r) ∩ O = ∅ for every obstacle O}``,
computed once as the polygon ``erode(Ω, r) ∖ ⋃ dilate(O, r)``.  Disk buffers are polygonal; the radius
is inflated by ``1 / cos(π / (4·QUAD_SEGMENTS))`` so the polygonal dilation contains the exact one
(conservative: never calls a colliding placement free).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError
from rip_opt.world.geometry import as_points, segments, signed_distance, union_of
from rip_opt.world.shapes import QUAD_SEGMENTS, Obstacle, Point2, Region, as_vertices

#: Factor making a polygonal buffer of radius r contain the exact disk of radius r.
BUFFER_INFLATION = 1.0 / math.cos(math.pi / (4 * QUAD_SEGMENTS))


@dataclass(frozen=True)
class Workspace:
    """The workspace: a boundary polygon, the known obstacles (the map) and named regions.

    Parameters
    ----------
    boundary : sequence of (float, float)
        The vertices of the workspace polygon Ω (m).
    obstacles : tuple of Obstacle
        The known obstacles (the robot's map).
    regions : tuple of Region
        The named goal regions.
    """

    boundary: tuple[Point2, ...]
    obstacles: tuple[Obstacle, ...] = ()
    regions: tuple[Region, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "boundary", as_vertices(self.boundary, "workspace boundary"))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        object.__setattr__(self, "regions", tuple(self.regions))
        names = [r.name for r in self.regions]
        if len(set(names)) != len(names):
            raise GeometryError(f"region names must be unique, got {names}")
        outline = Polygon(self.boundary)
        for region in self.regions:
            if not outline.covers(region.geometry):
                raise GeometryError(f"region {region.name!r} is not inside the workspace boundary")

    @cached_property
    def boundary_geometry(self) -> BaseGeometry:
        return Polygon(self.boundary)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the boundary."""
        b = self.boundary_geometry.bounds
        return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))

    def region(self, name: str) -> Region:
        """The region called ``name``; raises with the list of known names otherwise."""
        for region in self.regions:
            if region.name == name:
                return region
        raise GeometryError(f"unknown region {name!r}; known regions: {[r.name for r in self.regions]}")

    def region_at(self, point: object) -> str | None:
        """The name of the region whose polygon covers ``point``, or None: the region a put-down there is a
        release into (regions do not overlap: the loader refuses overlapping ones, so only a point on an edge
        shared by two could match both, and the first listed wins)."""
        x, y = (float(v) for v in np.asarray(point, dtype=float).reshape(2))
        for region in self.regions:
            if region.geometry.covers(Point(x, y)):
                return region.name
        return None

    def with_obstacles(self, extra: Iterable[Obstacle]) -> Workspace:
        """The same workspace with ``extra`` obstacles added to the map."""
        return Workspace(self.boundary, (*self.obstacles, *extra), self.regions)

    def free_space(self, radius: float, extra_obstacles: Iterable[Obstacle] = ()) -> FreeSpace:
        """Free space of a disk of ``radius`` among the known obstacles plus ``extra_obstacles``."""
        geoms = [o.geometry for o in (*self.obstacles, *extra_obstacles)]
        return FreeSpace(self.boundary_geometry, geoms, radius)

    def boundary_distance(self, points: object) -> tuple[np.ndarray, np.ndarray]:
        """Distance from each point to the boundary (positive inside Ω) and its gradient (inward)."""
        pts = as_points(points)
        outline = self.boundary_geometry
        d, g = signed_distance(pts, [outline])
        # signed_distance is negative inside the polygon: flip so inside is positive.
        return -d, -g


class FreeSpace:
    """Prepared free space of a disk of radius ``r`` (docs/concepts/models.md#workspace) with vectorised queries.

    Parameters
    ----------
    boundary : shapely Polygon
        The workspace polygon.
    obstacles : sequence of shapely geometries
        The obstacles to keep the disk off.
    radius : float
        The disk's radius ``r`` (m), non-negative.

    Raises
    ------
    GeometryError
        For a negative or non-finite radius.
    """

    def __init__(self, boundary: BaseGeometry, obstacles: Sequence[BaseGeometry], radius: float) -> None:
        if not (math.isfinite(radius) and radius >= 0):
            raise GeometryError(f"robot radius must be non-negative and finite, got {radius}")
        self.radius = float(radius)
        self.obstacles = tuple(obstacles)
        inflated = self.radius * BUFFER_INFLATION
        eroded = boundary.buffer(-inflated, quad_segs=QUAD_SEGMENTS) if inflated > 0 else boundary
        blocked = union_of(o.buffer(inflated, quad_segs=QUAD_SEGMENTS) if inflated > 0 else o
                           for o in self.obstacles)
        region = eroded.difference(blocked) if not blocked.is_empty else eroded
        self.region: BaseGeometry = region
        shapely.prepare(self.region)

    @property
    def is_empty(self) -> bool:
        return bool(self.region.is_empty)

    def contains(self, points: object) -> np.ndarray:
        """``(n,)`` bool: the disk of radius r centred at each point lies in free space (closed)."""
        pts = as_points(points)
        return np.asarray(shapely.intersects_xy(self.region, pts[:, 0], pts[:, 1]), dtype=bool)

    def segments_free(self, starts: object, ends: object) -> np.ndarray:
        """``(n,)`` bool: the disk swept along ``starts[k] → ends[k]`` stays in free space."""
        a = as_points(starts, "starts")
        b = as_points(ends, "ends")
        if a.shape[0] == 1 and b.shape[0] > 1:
            a = np.repeat(a, b.shape[0], axis=0)
        if a.shape != b.shape:
            raise GeometryError(f"starts and ends must have the same shape, got {a.shape} and {b.shape}")
        return np.asarray(shapely.covers(self.region, segments(a, b)), dtype=bool)

    def clearance(self, points: object) -> np.ndarray:
        """Signed distance from each point to the complement of free space (≥ 0 iff free)."""
        pts = as_points(points)
        d, _ = signed_distance(pts, [self.region])
        return -d
