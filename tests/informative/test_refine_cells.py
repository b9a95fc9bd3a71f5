"""Cells and shadows of the refinement (rip_opt/informative/cells.py, visibility.py) against brute force.

References: shapely predicates on sampled points (the cell lies in free space, holds its segment,
its half-planes describe its polygon) and the line-of-sight checker of the world model (a point is in
the shadow region iff its segment to the mean is blocked).
"""

from __future__ import annotations

import numpy as np
import shapely

from rip_opt.informative.cells import Cell, CellFailure, grow_cell
from rip_opt.informative.visibility import shadow_region
from rip_opt.world.geometry import SightChecker
from rip_opt.world.shapes import CircleObstacle, PolygonObstacle
from rip_opt.world.workspace import FreeSpace


def random_obstacles(rng: np.random.Generator, n: int) -> list[shapely.Polygon]:
    out = []
    for j in range(n):
        c = rng.uniform(0.5, 7.5, size=2)
        if j % 3 == 0:  # a non-convex L shape
            a, b = rng.uniform(0.3, 0.8, size=2)
            poly = shapely.Polygon(c + np.array([[0, 0], [2 * a, 0], [2 * a, b], [a, b], [a, 2 * b], [0, 2 * b]]))
        elif j % 3 == 1:
            poly = CircleObstacle(f"c{j}", tuple(c), float(rng.uniform(0.2, 0.6))).geometry
        else:
            h = rng.uniform(0.2, 0.7, size=2)
            poly = PolygonObstacle(f"b{j}", (tuple(c - h), (c[0] + h[0], c[1] - h[1]), tuple(c + h),
                                             (c[0] - h[0], c[1] + h[1]))).geometry
        out.append(poly)
    return out


def test_cells_are_free_convex_and_hold_their_segment() -> None:
    rng = np.random.default_rng(5)
    boundary = shapely.box(0.0, 0.0, 8.0, 8.0)
    checked = 0
    for _ in range(12):
        obstacles = random_obstacles(rng, 5)
        free = FreeSpace(boundary, obstacles, 0.25)
        mu = rng.uniform(1.0, 7.0, size=2)
        for _ in range(6):
            a = rng.uniform(0.5, 7.5, size=2)
            b = a + rng.uniform(-0.6, 0.6, size=2)
            if not (free.contains(np.vstack([a, b])).all() and free.segments_free(a[None], b[None])[0]):
                continue
            if min(np.linalg.norm(a - mu), np.linalg.norm(b - mu)) < 0.8:
                continue
            frame = shapely.box(*(np.minimum(a, b) - 1.0), *(np.maximum(a, b) + 1.0))
            cell = grow_cell(a, b, frame.difference(free.region), margin=1.0, clearance=1e-3, disk_center=mu,
                             disk_radius=0.45)
            if isinstance(cell, CellFailure):
                continue
            checked += 1
            assert cell.contains(np.vstack([a, b])).all()
            assert np.allclose(np.linalg.norm(cell.a, axis=1), 1.0)
            # the polygon and the half-planes agree, and the polygon is convex
            poly = cell.polygon
            assert abs(poly.convex_hull.area - poly.area) <= 1e-9
            pts = rng.uniform(np.minimum(a, b) - 1.1, np.maximum(a, b) + 1.1, size=(3000, 2))
            inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
            by_rows = cell.contains(pts, tol=-1e-7)
            assert np.array_equal(inside[by_rows], np.ones(by_rows.sum(), dtype=bool))
            # every point of the cell is free and off the target's disk; segments inside stay free
            assert free.contains(pts[by_rows]).all()
            assert (np.linalg.norm(pts[by_rows] - mu, axis=1) > 0.45).all()
            some = pts[by_rows][:40]
            if some.shape[0] >= 2:
                assert free.segments_free(some[:-1], some[1:]).all()
    assert checked >= 25


def test_segment_touching_an_obstacle_has_no_cell() -> None:
    blocked = shapely.box(1.0, -1.0, 2.0, 1.0)
    result = grow_cell([0.0, 0.0], [1.0, 0.0], blocked, margin=1.0, clearance=1e-3)
    assert isinstance(result, CellFailure) and "touches" in result.reason
    inside_disk = grow_cell([0.0, 0.0], [1.0, 0.0], shapely.GeometryCollection(), margin=1.0, clearance=1e-3,
                            disk_center=[1.2, 0.0], disk_radius=0.45)
    assert isinstance(inside_disk, CellFailure) and "disk" in inside_disk.reason


def test_shadow_region_matches_line_of_sight() -> None:
    rng = np.random.default_rng(9)
    for _ in range(6):
        obstacles = random_obstacles(rng, 4)
        mu = rng.uniform(0.5, 7.5, size=2)
        if any(o.buffer(0.05).contains(shapely.Point(*mu)) for o in obstacles):
            continue
        shadows = shadow_region(mu, obstacles, reach=25.0)
        assert shadows is not None
        sight = SightChecker(obstacles)
        pts = rng.uniform(0.0, 8.0, size=(4000, 2))
        near_edge = shapely.distance(shadows.boundary, shapely.points(pts)) < 1e-6
        in_shadow = shapely.contains_xy(shadows, pts[:, 0], pts[:, 1])
        blocked = ~sight.visible(pts, np.broadcast_to(mu, pts.shape))
        assert np.array_equal(in_shadow[~near_edge], blocked[~near_edge])


def test_mean_inside_an_obstacle_has_no_visible_region() -> None:
    assert shadow_region([0.5, 0.5], [shapely.box(0.0, 0.0, 1.0, 1.0)], reach=5.0) is None
    assert shadow_region([3.0, 3.0], [], reach=5.0).is_empty  # type: ignore[union-attr]


def test_visibility_cell_sees_the_mean() -> None:
    rng = np.random.default_rng(2)
    wall = shapely.box(3.0, 2.0, 3.4, 5.0)
    mu = np.array([5.0, 3.5])
    shadows = shadow_region(mu, [wall], reach=20.0)
    assert shadows is not None
    free = FreeSpace(shapely.box(0.0, 0.0, 8.0, 8.0), [wall], 0.25)
    a, b = np.array([1.5, 7.0]), np.array([2.0, 7.3])  # above the wall's shadow
    frame = shapely.box(0.5, 6.0, 3.0, 8.0)
    blocked = frame.difference(free.region).union(shadows.intersection(frame))
    cell = grow_cell(a, b, blocked, margin=1.0, clearance=1e-3, visibility=True)
    assert isinstance(cell, Cell)
    pts = rng.uniform([0.5, 6.0], [3.0, 8.0], size=(2000, 2))
    inside = pts[cell.contains(pts)]
    assert inside.shape[0] > 100
    assert SightChecker([wall]).visible(inside, np.broadcast_to(mu, inside.shape)).all()
