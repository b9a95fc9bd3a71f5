"""Seeded random worlds that satisfy the separation assumptions of the reactive controller.

Used by the convergence tests and the benchmarks (:func:`world_at_density` scales the workspace
with the number of polygons, so worlds of 10 and 200 polygons are equally crowded).  A world is a
square workspace with mapped polygons (random star-shaped, generally non-convex; optionally a
rectangular wall standing on the boundary) and unknown strongly convex obstacles (disks and
ellipses of bounded aspect ratio).  Every pair of obstacles, dilated by the robot radius, is at least
``2 (varepsilon + r) + gap`` apart, so the collars of the diffeomorphism are disjoint and no unknown
obstacle enters one; the start and the goal keep a clearance from everything; ``field_margin`` is the
extra radius the controller's field uses (ControllerParams.field_margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import GeometryError


@dataclass(frozen=True)
class RandomWorld:
    """A random test world; ``familiar`` polygons are mapped, ``convex`` obstacles are unknown."""

    workspace: Polygon
    familiar: tuple[Polygon, ...]
    convex: tuple[BaseGeometry, ...]
    start: np.ndarray
    goal: np.ndarray
    robot_radius: float
    seed: int

    @property
    def obstacles(self) -> tuple[BaseGeometry, ...]:
        return (*self.familiar, *self.convex)


def star_polygon(rng: np.random.Generator, center: np.ndarray, size: float, n_vertices: int) -> Polygon:
    """A random star-shaped polygon around ``center`` with radii in ``[0.45, 1] · size``."""
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, n_vertices))
    gaps = np.diff(np.concatenate([angles, angles[:1] + 2 * np.pi]))
    if gaps.max() > np.pi * 0.9:
        angles = np.linspace(0.0, 2.0 * np.pi, n_vertices, endpoint=False) + rng.uniform(0, 1)
    radii = size * rng.uniform(0.45, 1.0, n_vertices)
    pts = center + np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    poly = Polygon(pts)
    if not poly.is_valid:
        poly = poly.convex_hull
    return poly


def random_world(
    seed: int,
    *,
    size: float = 10.0,
    robot_radius: float = 0.2,
    n_polygons: int = 3,
    n_convex: int = 2,
    wall_probability: float = 0.5,
    varepsilon: float = 0.4,
    gap: float = 0.3,
    field_margin: float = 0.1,
    max_tries: int = 2000,
) -> RandomWorld:
    """A world drawn with ``numpy.random.default_rng(seed)``; raises GeometryError if it cannot place
    everything within ``max_tries`` draws."""
    rng = np.random.default_rng(seed)
    ws = box(0.0, 0.0, size, size)
    sep = 2.0 * (varepsilon + robot_radius + field_margin) + gap
    placed: list[BaseGeometry] = []
    familiar: list[Polygon] = []
    convex: list[BaseGeometry] = []
    inner = ws.buffer(-(robot_radius + field_margin + varepsilon + gap))

    def fits(g: BaseGeometry, need_inside: bool = True) -> bool:
        if need_inside and not inner.contains(g):
            return False
        return all(g.distance(o) >= sep for o in placed)

    n_wall = 0
    if rng.uniform() < wall_probability:
        side = int(rng.integers(4))
        length = rng.uniform(0.2, 0.35) * size
        thick = rng.uniform(0.25, 0.5)
        pos = rng.uniform(0.3, 0.7) * size
        if side == 0:
            wall = box(pos - thick / 2, 0.0, pos + thick / 2, length)
        elif side == 1:
            wall = box(pos - thick / 2, size - length, pos + thick / 2, size)
        elif side == 2:
            wall = box(0.0, pos - thick / 2, length, pos + thick / 2)
        else:
            wall = box(size - length, pos - thick / 2, size, pos + thick / 2)
        familiar.append(wall)
        placed.append(wall)
        n_wall = 1
    tries = 0
    while len(familiar) - n_wall < n_polygons:
        tries += 1
        if tries > max_tries:
            raise GeometryError(f"could not place {n_polygons} polygons in a {size} m world (seed {seed})")
        c = rng.uniform(0.15 * size, 0.85 * size, 2)
        poly = star_polygon(rng, c, rng.uniform(0.5, 1.1), int(rng.integers(5, 9)))
        if fits(poly):
            familiar.append(poly)
            placed.append(poly)
    while len(convex) < n_convex:
        tries += 1
        if tries > max_tries:
            raise GeometryError(f"could not place {n_convex} convex obstacles (seed {seed})")
        c = rng.uniform(0.15 * size, 0.85 * size, 2)
        a = rng.uniform(0.3, 0.7)
        if rng.uniform() < 0.5:
            g: BaseGeometry = Point(c).buffer(a, quad_segs=16)
        else:
            b = a * rng.uniform(0.5, 1.0)
            g = affinity.rotate(affinity.scale(Point(c).buffer(1.0, quad_segs=16), a, b), rng.uniform(0, 180))
        if fits(g):
            convex.append(g)
            placed.append(g)
    union = shapely.unary_union(placed)
    free_box = ws.buffer(-(robot_radius + field_margin + 0.3))

    def free_point(clearance: float) -> np.ndarray:
        nonlocal tries
        while True:
            tries += 1
            if tries > max_tries * 5:
                raise GeometryError(f"could not place start/goal (seed {seed})")
            q = rng.uniform(0.0, size, 2)
            p = Point(q)
            if free_box.contains(p) and union.distance(p) >= robot_radius + field_margin + clearance:
                return q

    goal = free_point(0.6)
    start = free_point(0.3)
    while np.linalg.norm(start - goal) < 0.3 * size:
        start = free_point(0.3)
    return RandomWorld(ws, tuple(familiar), tuple(convex), start, goal, robot_radius, seed)


def world_at_density(seed: int, n_polygons: int, *, area_per_polygon: float = 25.0, n_convex: int = 2,
                     wall_probability: float = 1.0, **kwargs: float) -> RandomWorld:
    """A :func:`random_world` with ``n_polygons`` polygons in a square of side
    ``sqrt(n_polygons · area_per_polygon)`` (at least 10 m): the same density whatever the count.

    Parameters
    ----------
    seed : int
        Seed of the world's generator.
    n_polygons : int
        Number of mapped polygons (besides the wall, if any).
    area_per_polygon : float
        Workspace area per polygon (m²); the default 25 m² places 200 polygons in about a second.
    n_convex : int
        Number of unknown convex obstacles.
    wall_probability : float
        Probability of a wall standing on the boundary.
    **kwargs
        Passed on to :func:`random_world`.

    Returns
    -------
    RandomWorld
        The world.

    Raises
    ------
    GeometryError
        If the polygons cannot be placed.
    """
    size = max(10.0, float(np.sqrt(n_polygons * area_per_polygon)))
    tries = int(kwargs.pop("max_tries", 2000 + 400 * n_polygons))
    return random_world(seed, size=size, n_polygons=n_polygons, n_convex=n_convex,
                        wall_probability=wall_probability, max_tries=tries, **kwargs)
