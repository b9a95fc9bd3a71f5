"""Obstacles, regions and movable objects: the values every part of rip_opt shares (docs/concepts/models.md#workspace).

Coordinates are metres.  Each shape is a frozen dataclass holding plain tuples (hashable, picklable)
and exposes its shapely geometry through a cached property.  Polygons are *familiar* obstacles
(identified and localised the moment any part is sensed) unless ``familiar=False``; circles and
ellipses are the strongly convex *unknown* obstacles seen only through range readings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
import shapely.affinity
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError

#: Number of segments per quarter circle used when a disk is turned into a polygon.
QUAD_SEGMENTS = 16

Point2 = tuple[float, float]


def as_point(value: object, what: str) -> Point2:
    """Validate a 2-vector of finite floats and return it as a tuple."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (2,):
        raise GeometryError(f"{what}: expected a 2-vector [x, y], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{what}: coordinates must be finite, got {arr.tolist()}")
    return (float(arr[0]), float(arr[1]))


def as_vertices(value: object, what: str) -> tuple[Point2, ...]:
    """Validate a simple polygon's vertex list (n ≥ 3, finite, non-zero area, not self-intersecting)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3:
        raise GeometryError(f"{what}: expected at least 3 vertices [[x, y], ...], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{what}: vertex coordinates must be finite")
    poly = Polygon(arr)
    if not poly.is_valid or poly.area <= 0.0:
        raise GeometryError(f"{what}: vertices do not form a simple polygon of positive area")
    if not poly.exterior.is_ccw:
        arr = arr[::-1]
    return tuple((float(x), float(y)) for x, y in arr)


@dataclass(frozen=True)
class PolygonObstacle:
    """A polygonal obstacle; ``familiar`` ones are identified whole once any part is sensed.

    Parameters
    ----------
    name : str
        Unique name in the scenario.
    vertices : sequence of (float, float)
        The polygon's vertices (m), stored counter-clockwise.
    familiar : bool
        Whether the robot recognises it whole the moment a ray hits it.
    """

    name: str
    vertices: tuple[Point2, ...]
    familiar: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", as_vertices(self.vertices, f"obstacle {self.name!r}"))

    kind = "polygon"

    @cached_property
    def geometry(self) -> BaseGeometry:
        return Polygon(self.vertices)

    @property
    def is_convex(self) -> bool:
        hull = self.geometry.convex_hull
        return bool(abs(hull.area - self.geometry.area) <= 1e-9 * max(1.0, hull.area))


@dataclass(frozen=True)
class CircleObstacle:
    """A disk obstacle of ``radius`` around ``center``: strongly convex, seen only through range rays.

    Parameters
    ----------
    name : str
        Unique name in the scenario.
    center : (float, float)
        Centre (m).
    radius : float
        Radius (m), positive.
    """

    name: str
    center: Point2
    radius: float
    familiar: bool = field(default=False, init=False)

    kind = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, f"obstacle {self.name!r} center"))
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise GeometryError(f"obstacle {self.name!r}: radius must be positive, got {self.radius}")

    @cached_property
    def geometry(self) -> BaseGeometry:
        return Point(self.center).buffer(self.radius, quad_segs=QUAD_SEGMENTS)

    @property
    def is_convex(self) -> bool:
        return True


@dataclass(frozen=True)
class EllipseObstacle:
    """An ellipse with semi-axes ``(a, b)`` rotated by ``angle`` (rad): strongly convex, unknown.

    Parameters
    ----------
    name : str
        Unique name in the scenario.
    center : (float, float)
        Centre (m).
    semi_axes : (float, float)
        Semi-axes ``(a, b)`` (m), positive.
    angle : float
        Rotation of the ``a`` axis from the x axis (rad).
    """

    name: str
    center: Point2
    semi_axes: Point2
    angle: float = 0.0
    familiar: bool = field(default=False, init=False)

    kind = "ellipse"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", as_point(self.center, f"obstacle {self.name!r} center"))
        axes = as_point(self.semi_axes, f"obstacle {self.name!r} semi_axes")
        if min(axes) <= 0:
            raise GeometryError(f"obstacle {self.name!r}: semi_axes must be positive, got {axes}")
        object.__setattr__(self, "semi_axes", axes)
        if not math.isfinite(self.angle):
            raise GeometryError(f"obstacle {self.name!r}: angle must be finite")

    @cached_property
    def geometry(self) -> BaseGeometry:
        unit = Point(0.0, 0.0).buffer(1.0, quad_segs=QUAD_SEGMENTS)
        a, b = self.semi_axes
        c, s = math.cos(self.angle), math.sin(self.angle)
        return shapely.affinity.affine_transform(unit, [a * c, -b * s, a * s, b * c, *self.center])

    @property
    def is_convex(self) -> bool:
        return True


Obstacle = PolygonObstacle | CircleObstacle | EllipseObstacle


@dataclass(frozen=True)
class Region:
    """A named goal region ℓ_j (a polygon); its target is the centroid.

    Parameters
    ----------
    name : str
        The name used in ``release(o, name)``.
    vertices : sequence of (float, float)
        The polygon's vertices (m).
    """

    name: str
    vertices: tuple[Point2, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", as_vertices(self.vertices, f"region {self.name!r}"))

    @cached_property
    def geometry(self) -> BaseGeometry:
        return Polygon(self.vertices)

    @property
    def centroid(self) -> np.ndarray:
        c = self.geometry.centroid
        return np.array([c.x, c.y])


@dataclass(frozen=True)
class MovableObject:
    """A disk-shaped movable object: its true centre (simulation truth) and the Gaussian prior over it.

    Parameters
    ----------
    name : str
        The name used in ``grasp(name)``.
    radius : float
        Radius ``ρ_i`` (m).
    true_position : (float, float)
        The true centre ``p_i`` (known to the simulator only).
    prior_mean : (float, float)
        The prior mean ``μ_i``.
    prior_cov : 2x2 array_like
        The prior covariance ``Σ_i`` (symmetric positive definite).
    """

    name: str
    radius: float
    true_position: Point2
    prior_mean: Point2
    prior_cov: tuple[Point2, Point2]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise GeometryError(f"object {self.name!r}: radius must be positive, got {self.radius}")
        object.__setattr__(self, "true_position", as_point(self.true_position, f"object {self.name!r} position"))
        object.__setattr__(self, "prior_mean", as_point(self.prior_mean, f"object {self.name!r} prior_mean"))
        cov = np.asarray(self.prior_cov, dtype=float)
        if cov.shape != (2, 2) or not np.all(np.isfinite(cov)):
            raise GeometryError(f"object {self.name!r}: prior_cov must be a finite 2x2 matrix")
        object.__setattr__(self, "prior_cov", ((float(cov[0, 0]), float(cov[0, 1])),
                                               (float(cov[1, 0]), float(cov[1, 1]))))

    @cached_property
    def geometry(self) -> BaseGeometry:
        return Point(self.true_position).buffer(self.radius, quad_segs=QUAD_SEGMENTS)

    def disk_at(self, center: object) -> BaseGeometry:
        """The object's disk placed at ``center``."""
        return Point(as_point(center, f"object {self.name!r} center")).buffer(self.radius, quad_segs=QUAD_SEGMENTS)
