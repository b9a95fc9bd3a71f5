"""Range sensor and sensing against the implementations they replaced, and against exact geometry.

The references below are the earlier implementations, kept here verbatim in behaviour: every scan
stacked the edges of all geometries anew and drew each movable object as a shapely ``buffer`` polygon
(64 sides); the signed distance reduced per polygon in a Python loop; the half-plane clip went edge by
edge.  Polygon scans, distances and clips must be bit-identical; disks are now exact circles, so a
ray's range may differ from the 64-gon's by at most the polygon's sagitta ``r (1 − cos(π/64))``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point

from rip_opt.reactive.convex import clip_halfplane
from rip_opt.reactive.distance import EdgeSet
from rip_opt.reactive.random_worlds import random_world
from rip_opt.reactive.range_sensor import RangeSensor, simulate_range_scan
from rip_opt.reactive.sensed import sense

N_RAYS, MAX_RANGE = 90, 3.0
SAGITTA = 1.0 - math.cos(math.pi / 64)  # per unit radius, for quad_segs = 16


def old_scan(pose, geometries, n_rays, max_range):
    """The earlier ``simulate_range_scan``: edges of every geometry stacked at each call."""
    q = np.asarray(pose, dtype=float)
    edges = EdgeSet.from_geometries(list(geometries))
    angles = q[2] + 2.0 * np.pi * np.arange(n_rays) / n_rays
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    origin = q[:2]
    ranges = np.full(n_rays, float(max_range))
    hit_index = np.full(n_rays, -1, dtype=int)
    if edges.count > 0:
        e = edges.b - edges.a
        w = edges.a - origin
        den = u[:, None, 0] * (-e[None, :, 1]) - u[:, None, 1] * (-e[None, :, 0])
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
    return ranges, hit_index


def old_signed_distance(edges: EdgeSet, p: np.ndarray):
    """The earlier per-polygon loop."""
    ab = edges.b - edges.a
    ap = p - edges.a
    denom = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", ap, ab) / np.where(denom > 0, denom, 1.0), 0.0, 1.0)
    near = edges.a + t[:, None] * ab
    diff = p - near
    d2 = np.einsum("ij,ij->i", diff, diff)
    idx = np.empty(edges.count, dtype=int)
    ends = np.append(edges.starts[1:], len(d2))
    for k in range(edges.count):
        s, e = edges.starts[k], ends[k]
        idx[k] = s + int(np.argmin(d2[s:e]))
    dist = np.sqrt(d2[idx])
    nearest = near[idx]
    ay, by = edges.a[:, 1], edges.b[:, 1]
    straddle = (ay > p[1]) != (by > p[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = edges.a[:, 0] + (p[1] - ay) * ab[:, 0] / np.where(ab[:, 1] != 0, ab[:, 1], 1.0)
    crossings = np.add.reduceat((straddle & (p[0] < xcross)).astype(int), edges.starts)
    inside = crossings % 2 == 1
    safe = np.where(dist > 0, dist, 1.0)
    grad = (p - nearest) / safe[:, None]
    grad[dist == 0] = 0.0
    return np.where(inside, -dist, dist), np.where(inside[:, None], -grad, grad), nearest


def old_clip(vertices, point, normal):
    """The earlier edge-by-edge Sutherland–Hodgman clip."""
    s = (vertices - point) @ normal
    if np.all(s >= 0):
        return vertices
    if np.all(s <= 0):
        return np.empty((0, 2))
    out = []
    m = len(vertices)
    for k in range(m):
        j = (k + 1) % m
        if s[k] >= 0:
            out.append(vertices[k])
        if (s[k] >= 0) != (s[j] >= 0):
            out.append(vertices[k] + s[k] / (s[k] - s[j]) * (vertices[j] - vertices[k]))
    res = np.asarray(out)
    return res if len(res) >= 3 else np.empty((0, 2))


def _worlds_and_poses(n_poses: int, seed: int = 0):
    """Random worlds (polygons, convex obstacles, 3 movable disks) and free poses in them."""
    rng = np.random.default_rng(seed)
    out = []
    for w in range(6):
        world = random_world(100 + w, n_polygons=4, n_convex=2)
        centers = rng.uniform(1.0, 9.0, size=(3, 2))
        radii = rng.uniform(0.15, 0.4, size=3)
        disks = [Point(c).buffer(r, quad_segs=16) for c, r in zip(centers, radii, strict=True)]
        blocked = shapely.unary_union([*world.obstacles, *disks])
        poses = []
        while len(poses) < n_poses // 6 + 1:
            q = rng.uniform(0.3, 9.7, 2)
            if not blocked.contains(Point(q)):
                poses.append(np.array([*q, rng.uniform(-math.pi, math.pi)]))
        out.append((world, centers, radii, disks, poses))
    return out


def _assert_same_scan(sensor: RangeSensor, world, pose: np.ndarray) -> None:
    """The sensor's scan equals the reference implementation's, ranges and hit indices bit for bit."""
    new = sensor.scan(pose, N_RAYS, MAX_RANGE)
    ranges, hit_index = old_scan(pose, world.obstacles, N_RAYS, MAX_RANGE)
    np.testing.assert_array_equal(new.ranges, ranges)
    np.testing.assert_array_equal(new.hit_index, hit_index)


def test_polygon_scans_are_bit_identical_to_the_old_sensor_on_300_poses():
    count = 0
    for world, _c, _r, _d, poses in _worlds_and_poses(300):
        sensor = RangeSensor(world.obstacles)  # edges stacked once, reused for every pose
        for pose in poses:
            _assert_same_scan(sensor, world, pose)
            count += 1
    assert count >= 300


def test_polygon_scans_are_bit_identical_on_grazing_and_vertex_poses():
    # the hard cases for per-edge arithmetic: a ray aimed exactly at a vertex, a sensor a hair's breadth
    # from an edge or a vertex (inside and outside), and rays along an edge
    rng = np.random.default_rng(7)
    count = 0
    for w in range(4):
        world = random_world(200 + w, n_polygons=4, n_convex=2)
        sensor = RangeSensor(world.obstacles)
        vertices = np.vstack([np.asarray(g.exterior.coords)[:-1] for g in world.obstacles])
        for _ in range(80):
            v = vertices[rng.integers(len(vertices))]
            kind = rng.integers(3)
            if kind == 0:  # aim ray 0 (or another ray) exactly at a vertex from a random point
                q = rng.uniform(0.3, 9.7, 2)
                k = int(rng.integers(N_RAYS))
                psi = math.atan2(v[1] - q[1], v[0] - q[0]) - 2.0 * np.pi * k / N_RAYS
            elif kind == 1:  # next to a vertex
                q = v + rng.choice([1e-12, 1e-9, 1e-6]) * rng.normal(size=2)
                psi = rng.uniform(-math.pi, math.pi)
            else:  # on or next to an edge, looking along it
                u = vertices[(np.flatnonzero((vertices == v).all(axis=1))[0] + 1) % len(vertices)]
                q = v + rng.uniform(-0.2, 1.2) * (u - v) + rng.choice([0.0, 1e-12, 1e-8]) * rng.normal(size=2)
                psi = math.atan2(u[1] - v[1], u[0] - v[0])
            _assert_same_scan(sensor, world, np.array([q[0], q[1], psi]))
            count += 1
    assert count >= 300


def test_scans_with_exact_disks_agree_with_the_old_polygon_disks_on_300_poses():
    count = grazing = 0
    for world, centers, radii, disks, poses in _worlds_and_poses(300, seed=1):
        sensor = RangeSensor(world.obstacles)
        n_static = len(world.obstacles)
        for pose in poses:
            new = sensor.scan(pose, N_RAYS, MAX_RANGE, centers, radii)
            ranges, hit_index = old_scan(pose, [*world.obstacles, *disks], N_RAYS, MAX_RANGE)
            # A ray passing within a sagitta of a circle may hit the circle and miss the 64-gon (or the
            # reverse); every other ray hits the same geometry at a range within one sagitta.
            u = np.column_stack([np.cos(new.angles), np.sin(new.angles)])
            w = centers - pose[:2]
            along = u @ w.T
            miss = np.abs(u[:, 0:1] * w[None, :, 1] - u[:, 1:2] * w[None, :, 0])  # distance ray–centre
            near_edge = ((np.abs(miss - radii) <= SAGITTA * radii + 1e-9) & (along > 0)).any(axis=1)
            same = ~near_edge
            grazing += int(near_edge.sum())
            np.testing.assert_array_equal(new.hit_index[same], hit_index[same])
            on_disk = same & (new.hit_index >= n_static)
            on_poly = same & (new.hit_index < n_static)
            np.testing.assert_array_equal(new.ranges[on_poly], ranges[on_poly])
            # Same disk: the new end point is on the circle, the old one on the inscribed 64-gon (between
            # radius r cos(π/64) and r from the centre), and the circle is met first.
            j = new.hit_index[on_disk] - n_static
            old_points = pose[:2] + ranges[on_disk, None] * u[on_disk]
            np.testing.assert_allclose(np.linalg.norm(new.points[on_disk] - centers[j], axis=1), radii[j],
                                       atol=1e-9)
            old_r = np.linalg.norm(old_points - centers[j], axis=1)
            assert np.all((old_r >= radii[j] * (1 - SAGITTA) - 1e-9) & (old_r <= radii[j] + 1e-9))
            assert np.all(new.ranges[on_disk] <= ranges[on_disk] + 1e-12)
            count += 1
    assert count >= 300
    assert grazing < 0.05 * count * N_RAYS


def _ring(kind: int, centre: np.ndarray, size: float, turn: float, clockwise: bool) -> shapely.Polygon:
    """A convex hexagon-ish ring, an L (non-convex) or a U (a pocket the sensor can stand in), turned
    by ``turn`` and listed clockwise or counter-clockwise."""
    shapes = {
        0: [(math.cos(a), math.sin(a)) for a in np.linspace(0, 2 * np.pi, 7)[:-1]],
        1: [(-1, -1), (1, -1), (1, -0.4), (-0.4, -0.4), (-0.4, 1), (-1, 1)],
        2: [(-1, -1), (1, -1), (1, 1), (0.5, 1), (0.5, -0.5), (-0.5, -0.5), (-0.5, 1), (-1, 1)],
    }
    pts = np.asarray(shapes[kind], dtype=float)
    rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    pts = centre + size * pts @ rot.T
    return shapely.Polygon(pts[::-1] if clockwise else pts)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_back_faces_left_out_change_no_scan_of_either_orientation(seed: int) -> None:
    """Convex and non-convex rings in both orientations, sensors around, between and in the pockets of
    the rings (outside them, and inside one): the scan equals the one over every edge, bit for bit."""
    rng = np.random.default_rng(seed)
    rings = [_ring(int(rng.integers(3)), rng.uniform(2.0, 8.0, 2), float(rng.uniform(0.4, 1.5)),
                   float(rng.uniform(0, 2 * np.pi)), bool(rng.integers(2))) for _ in range(4)]
    sensor = RangeSensor(rings)
    blocked = shapely.unary_union(rings)
    for k in range(12):
        q = rng.uniform(0.0, 10.0, 2)
        if k == 0:  # inside a ring: the ray leaves through an inner side
            q = np.asarray(shapely.get_coordinates(rings[0].representative_point())[0])
        elif blocked.covers(Point(q)):
            continue
        pose = np.array([q[0], q[1], rng.uniform(-math.pi, math.pi)])
        new = sensor.scan(pose, N_RAYS, MAX_RANGE)
        ranges, hit_index = old_scan(pose, rings, N_RAYS, MAX_RANGE)
        np.testing.assert_array_equal(new.ranges, ranges)
        np.testing.assert_array_equal(new.hit_index, hit_index)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_candidate_edges_kept_between_scans_change_no_scan_on_a_walk(seed: int) -> None:
    """A sensor walking in steps of 1–6 cm past and between rings of both orientations (so the candidate
    edges chosen with their slack serve several scans, and are chosen again once it has moved farther):
    every scan equals the one over every edge, bit for bit."""
    from rip_opt.reactive.range_sensor import CANDIDATE_SLACK

    rng = np.random.default_rng(seed)
    rings = [_ring(int(rng.integers(3)), rng.uniform(3.0, 7.0, 2), float(rng.uniform(0.3, 1.0)),
                   float(rng.uniform(0, 2 * np.pi)), bool(rng.integers(2))) for _ in range(3)]
    sensor = RangeSensor(rings)
    blocked = shapely.unary_union(rings)
    q = rng.uniform(2.0, 8.0, 2)
    psi = float(rng.uniform(-math.pi, math.pi))
    reused = scans = 0
    for _ in range(60):
        step = rng.uniform(0.01, 0.06)
        psi += float(rng.normal(0.0, 0.4))
        nxt = q + step * np.array([math.cos(psi), math.sin(psi)])
        if blocked.covers(Point(nxt)) or not (0.0 < nxt[0] < 10.0 and 0.0 < nxt[1] < 10.0):
            psi += math.pi
            continue
        q = nxt
        before = sensor._candidates
        pose = np.array([q[0], q[1], psi])
        new = sensor.scan(pose, N_RAYS, MAX_RANGE)
        reused += sensor._candidates is before
        scans += 1
        ranges, hit_index = old_scan(pose, rings, N_RAYS, MAX_RANGE)
        np.testing.assert_array_equal(new.ranges, ranges)
        np.testing.assert_array_equal(new.hit_index, hit_index)
    assert scans < 2 or reused > 0 or CANDIDATE_SLACK < 0.06  # steps of at most 6 cm: the second scan reuses


def test_disk_ranges_are_exact_against_shapely_rays():
    centers = np.array([[3.0, 3.0], [2.0, 6.0], [3.4, 4.6]])
    radii = np.array([0.7, 0.5, 0.3])
    pose = np.array([3.5, 4.5, 0.3])  # inside the third disk: the ray leaves it
    scan = simulate_range_scan(pose, [], 64, 4.0, centers, radii)
    circles = [LineString(np.column_stack([c[0] + r * np.cos(np.linspace(0, 2 * np.pi, 20001)),
                                           c[1] + r * np.sin(np.linspace(0, 2 * np.pi, 20001))]))
               for c, r in zip(centers, radii, strict=True)]
    union = shapely.unary_union(circles)
    for ang, got in zip(scan.angles, scan.ranges, strict=True):
        far = pose[:2] + 4.0 * np.array([np.cos(ang), np.sin(ang)])
        hit = LineString([pose[:2], far]).intersection(union)
        ref = 4.0 if hit.is_empty else Point(pose[:2]).distance(hit)
        assert got == pytest.approx(ref, abs=1e-6)  # the reference circle is a 20000-gon
    assert set(scan.hit_geometries) <= {0, 1, 2} and 2 in scan.hit_geometries


def test_sense_with_a_prebuilt_sensor_equals_sense_without_it():
    world, centers, radii, _d, poses = _worlds_and_poses(12, seed=2)[0]
    sensor = RangeSensor([*world.familiar, *world.convex])
    for pose in poses:
        a = sense(pose, world.familiar, (), world.convex, centers, radii, N_RAYS, MAX_RANGE, sensor=sensor)
        b = sense(pose, world.familiar, (), world.convex, centers, radii, N_RAYS, MAX_RANGE)
        np.testing.assert_array_equal(a.world.scan.ranges, b.world.scan.ranges)
        np.testing.assert_array_equal(a.world.movable_centers, b.world.movable_centers)
        assert a.world.convex_obstacles == b.world.convex_obstacles


def test_signed_distance_is_bit_identical_to_the_per_polygon_loop():
    rng = np.random.default_rng(5)
    for w in range(5):
        world = random_world(200 + w, n_polygons=5, n_convex=2, max_tries=20000)
        edges = EdgeSet.from_geometries(list(world.obstacles))
        for _ in range(200):
            p = rng.uniform(-1.0, 11.0, 2)
            for new, old in zip(edges.signed_distance(p), old_signed_distance(edges, p), strict=True):
                np.testing.assert_array_equal(new, old)


def test_queries_at_several_points_in_one_pass_equal_one_query_at_each():
    """``distances_and_gradients`` (the edges tiled once per point) against one query per point, bit for
    bit, also on a vertex (zero distance) and for a single polygon."""
    rng = np.random.default_rng(8)
    count = 0
    for w in range(4):
        world = random_world(300 + w, n_polygons=5, n_convex=2, max_tries=20000)
        for geoms in (list(world.obstacles), list(world.obstacles)[:1]):
            edges = EdgeSet.from_geometries(geoms)
            for _ in range(100):
                points = rng.uniform(-1.0, 11.0, (int(rng.integers(1, 4)), 2))
                if rng.random() < 0.2:
                    points[-1] = edges.a[rng.integers(len(edges.a))]
                sd, grad = edges.distances_and_gradients(points)
                for i, p in enumerate(points):
                    one_sd, one_grad = edges.distance_and_gradient(p)
                    np.testing.assert_array_equal(sd[i], one_sd)
                    np.testing.assert_array_equal(grad[i], one_grad)
                    count += 1
    assert count >= 800


def test_halfplane_clip_is_bit_identical_to_the_edge_loop():
    rng = np.random.default_rng(6)
    for i in range(3000):
        m = int(rng.integers(3, 40))
        ang = np.sort(rng.uniform(0, 2 * np.pi, m))
        v = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.5, 2.0)
        if i % 3 == 0:
            v = np.round(v, 1)  # repeated and collinear vertices, zero crossings
        point = v[rng.integers(m)] if i % 5 == 0 else rng.uniform(-1.0, 1.0, 2)
        th = rng.uniform(0, 2 * np.pi)
        normal = np.array([np.cos(th), np.sin(th)])
        new, old = clip_halfplane(v, point, normal), old_clip(v, point, normal)
        assert new.shape == old.shape
        np.testing.assert_array_equal(new, old)


def test_local_free_space_is_the_disk_cut_by_every_halfway_halfplane():
    """LF against shapely: the inscribed 32-gon of B(y, R/2) intersected with every half-plane
    (z − (y + q)/2)·(y − q) ≥ 0 of an obstacle point q (a large box clipped by the line)."""
    from rip_opt.reactive.local_freespace import _unit_polygon, local_free_space

    rng = np.random.default_rng(11)
    sensing_range, sides = 3.0, 32
    for i in range(400):
        y = rng.uniform(-2.0, 2.0, 2)
        q = y + rng.uniform(-3.5, 3.5, size=(int(rng.integers(0, 12)), 2))
        if i % 7 == 0 and len(q) > 1:
            q[1] = q[0]  # a repeated obstacle point
        lf = local_free_space(y, q, sensing_range, sides)
        reference = shapely.Polygon(y + 0.5 * sensing_range * _unit_polygon(sides))
        for point in q:
            n = (y - point) / np.linalg.norm(y - point)
            mid = 0.5 * (y + point)
            t = np.array([-n[1], n[0]])
            half = shapely.Polygon([mid + 50 * t, mid + 50 * t + 50 * n, mid - 50 * t + 50 * n, mid - 50 * t])
            reference = reference.intersection(half)
        if reference.area < 1e-9:
            assert len(lf) == 0 or shapely.Polygon(lf).area < 1e-9
            continue
        # a repeated cut leaves collinear (or repeated) vertices on the cut line: the same set
        cell = shapely.make_valid(shapely.Polygon(lf))
        assert shapely.Point(y).within(cell)
        assert cell.symmetric_difference(reference).area < 1e-9
        signed = 0.5 * float(np.sum(lf[:, 0] * np.roll(lf[:, 1], -1) - np.roll(lf[:, 0], -1) * lf[:, 1]))
        assert signed > 0  # counter-clockwise
    touching = local_free_space(np.zeros(2), np.zeros((1, 2)), sensing_range, sides)
    assert touching.shape == (0, 2)


def test_convex_cell_projections_match_shapely_and_the_array_functions():
    """ConvexCell.project is the nearest point of the polygon (shapely), along() lies on the chord's
    end or the goal's projection on it (shapely's intersection of the line with the polygon); both
    equal the array functions of rip_opt.reactive.convex bit for bit."""
    from shapely.ops import nearest_points

    from rip_opt.reactive.convex import line_interval, project_point
    from rip_opt.reactive.local_freespace import ConvexCell, local_free_space

    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(300):
        y = rng.uniform(-1.0, 1.0, 2)
        lf = local_free_space(y, y + rng.uniform(-3.0, 3.0, size=(int(rng.integers(1, 8)), 2)), 3.0, 32)
        if len(lf) == 0:
            continue
        cell, poly = ConvexCell(lf), shapely.Polygon(lf)
        goal = y + rng.normal(0.0, 2.0, 2)
        th = rng.uniform(-np.pi, np.pi)
        direction = np.array([np.cos(th), np.sin(th)])
        projected = cell.project(goal)
        np.testing.assert_array_equal(projected, project_point(lf, goal))
        reference = np.asarray(nearest_points(poly, Point(goal))[0].coords[0])
        np.testing.assert_allclose(projected, reference, atol=1e-9)
        lo, hi = cell.line_interval(y, direction)
        assert (lo, hi) == line_interval(lf, y, direction)
        chord = poly.intersection(LineString([y - 10 * direction, y + 10 * direction]))
        ends = sorted(float(np.dot(np.asarray(c) - y, direction)) for c in chord.coords)
        assert lo == pytest.approx(ends[0], abs=1e-9) and hi == pytest.approx(ends[-1], abs=1e-9)
        point = cell.along(y, direction, goal)
        t = float(np.clip(np.dot(goal - y, direction), ends[0], ends[-1]))
        np.testing.assert_allclose(point, y + t * direction, atol=1e-9)
        checked += 1
    assert checked > 200
