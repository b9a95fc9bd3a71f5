"""Free-space, segment, signed-distance and line-of-sight queries against brute-force shapely evaluation."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from rip_opt.errors import GeometryError
from rip_opt.world import (
    CircleObstacle,
    EllipseObstacle,
    PolygonObstacle,
    SightChecker,
    Workspace,
    signed_distance,
    signed_distances,
)
from rip_opt.world.geometry import box_gaps_squared, unique_rows

BOUNDARY = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]


def random_convex_polygon(rng: np.random.Generator, center: np.ndarray, size: float) -> list[tuple[float, float]]:
    angles = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 8)))
    radii = rng.uniform(0.4, 1.0, angles.size) * size
    pts = center + np.c_[radii * np.cos(angles), radii * np.sin(angles)]
    hull = Polygon(pts).convex_hull
    return list(hull.exterior.coords)[:-1]


def random_world(seed: int) -> tuple[Workspace, list]:
    rng = np.random.default_rng(seed)
    obstacles: list = []
    for k in range(int(rng.integers(1, 5))):
        center = rng.uniform(2, 8, 2)
        kind = k % 3
        if kind == 0:
            obstacles.append(PolygonObstacle(f"p{k}", random_convex_polygon(rng, center, 1.2)))
        elif kind == 1:
            obstacles.append(CircleObstacle(f"c{k}", tuple(center), float(rng.uniform(0.3, 1.0))))
        else:
            obstacles.append(EllipseObstacle(f"e{k}", tuple(center), (1.0, 0.4), float(rng.uniform(0, 3))))
    return Workspace(BOUNDARY, tuple(obstacles)), obstacles


def exact_disk_free(point: np.ndarray, radius: float, obstacles: list) -> float:
    """Brute-force margin: min over obstacles and boundary of (distance − r); ≥ 0 means free."""
    p = Point(point)
    outline = Polygon(BOUNDARY)
    margin = outline.exterior.distance(p) - radius if outline.contains(p) else -1.0
    for obstacle in obstacles:
        g = obstacle.geometry
        d = g.distance(p)
        margin = min(margin, d - radius if d > 0 else -1.0)
    return margin


@given(seed=st.integers(0, 10_000), radius=st.floats(0.05, 0.6))
def test_free_space_matches_brute_force(seed: int, radius: float) -> None:
    workspace, obstacles = random_world(seed)
    free = workspace.free_space(radius)
    rng = np.random.default_rng(seed + 1)
    pts = rng.uniform(-0.5, 10.5, (200, 2))
    got = free.contains(pts)
    margins = np.array([exact_disk_free(p, radius, obstacles) for p in pts])
    # Polygonal buffers are within 0.2 % of r (conservative); ignore points in that sliver.
    decided = np.abs(margins) > 0.01 * radius + 1e-9
    assert np.all(got[decided] == (margins[decided] >= 0))


@given(seed=st.integers(0, 10_000), radius=st.floats(0.05, 0.5))
def test_segments_match_brute_force(seed: int, radius: float) -> None:
    workspace, obstacles = random_world(seed)
    free = workspace.free_space(radius)
    rng = np.random.default_rng(seed + 2)
    a = rng.uniform(0.5, 9.5, (60, 2))
    b = a + rng.normal(0, 1.5, (60, 2))
    got = free.segments_free(a, b)
    outline = Polygon(BOUNDARY)
    for k in range(a.shape[0]):
        line = LineString([a[k], b[k]])
        margin = outline.exterior.distance(line) - radius if outline.contains(line) else -1.0
        for obstacle in obstacles:
            d = obstacle.geometry.distance(line)
            margin = min(margin, d - radius if d > 0 else -1.0)
        if abs(margin) > 0.01 * radius + 1e-9:
            assert got[k] == (margin >= 0), (k, margin)


@given(seed=st.integers(0, 10_000))
def test_line_of_sight_matches_brute_force(seed: int) -> None:
    _, obstacles = random_world(seed)
    sight = SightChecker([o.geometry for o in obstacles])
    rng = np.random.default_rng(seed + 3)
    a = rng.uniform(0, 10, (80, 2))
    b = rng.uniform(0, 10, (80, 2))
    got = sight.visible(a, b)
    expected = [not any(o.geometry.intersects(LineString([a[k], b[k]])) for o in obstacles) for k in range(80)]
    assert got.tolist() == expected


@given(seed=st.integers(0, 10_000))
def test_signed_distance_and_gradient(seed: int) -> None:
    _, obstacles = random_world(seed)
    geoms = [o.geometry for o in obstacles]
    rng = np.random.default_rng(seed + 4)
    pts = rng.uniform(0, 10, (50, 2))
    d, grad = signed_distances(pts, geoms)
    for j, g in enumerate(geoms):
        for k, p in enumerate(pts):
            inside = g.contains(Point(p))
            expected = -g.exterior.distance(Point(p)) if inside else g.distance(Point(p))
            assert d[k, j] == pytest.approx(expected, abs=1e-9)
    # Gradient: a unit vector, and a small step along it increases the distance at rate 1.
    h = 1e-5
    norms = np.linalg.norm(grad, axis=2)
    assert np.allclose(norms, 1.0)
    step, _ = signed_distances((pts[:, None, :] + h * grad).reshape(-1, 2), geoms)
    rate = (step.reshape(pts.shape[0], -1, len(geoms))[:, np.arange(len(geoms)), np.arange(len(geoms))] - d) / h
    away_from_kinks = np.abs(d) > 1e-3
    assert np.allclose(rate[away_from_kinks], 1.0, atol=1e-3)
    nearest, nearest_grad = signed_distance(pts, geoms)
    assert np.allclose(nearest, d.min(axis=1))
    assert nearest_grad.shape == (pts.shape[0], 2)


def test_boundary_distance_positive_inside() -> None:
    workspace = Workspace(BOUNDARY)
    d, g = workspace.boundary_distance([[1.0, 5.0], [5.0, 9.5]])
    assert d == pytest.approx([1.0, 0.5])
    assert np.allclose(g, [[1.0, 0.0], [0.0, -1.0]])


def test_bad_inputs_raise_clear_errors() -> None:
    workspace = Workspace(BOUNDARY)
    free = workspace.free_space(0.2)
    with pytest.raises(GeometryError, match="finite"):
        free.contains([[np.nan, 1.0]])
    with pytest.raises(GeometryError, match=r"shape \(n, 2\)"):
        free.contains([[1.0, 2.0, 3.0]])
    with pytest.raises(GeometryError, match="simple polygon"):
        PolygonObstacle("bow", [(0, 0), (1, 1), (1, 0), (0, 1)])
    with pytest.raises(GeometryError, match="radius must be positive"):
        CircleObstacle("c", (1, 1), -1.0)
    with pytest.raises(GeometryError, match="unknown region"):
        workspace.region("nowhere")


def test_vectorised_queries_use_shapely_arrays() -> None:
    workspace, _ = random_world(7)
    free = workspace.free_space(0.3)
    pts = np.random.default_rng(0).uniform(0, 10, (1000, 2))
    expected = shapely.intersects_xy(free.region, pts[:, 0], pts[:, 1])
    assert np.array_equal(free.contains(pts), expected)



_COORD = st.floats(-5, 5, allow_nan=False).map(lambda v: round(v, 6))  # no subnormals (GEOS warns on them)


@settings(max_examples=100, deadline=None)
@given(st.tuples(_COORD, _COORD, _COORD, _COORD), st.tuples(_COORD, _COORD, _COORD, _COORD),
       st.floats(0.01, 3), st.floats(0.01, 3))
def test_box_gaps_are_the_squared_distances_between_boxes(box: tuple[float, ...], other: tuple[float, ...],
                                                          w: float, h: float) -> None:
    """The squared gap of a box, and of a point, to a box equals shapely's squared distance between them."""
    x0, y0 = box[0], box[1]
    x1, y1 = x0 + w, y0 + h
    lo_x, hi_x = sorted(other[0:2])
    lo_y, hi_y = sorted(other[2:4])
    got = box_gaps_squared(np.array([lo_x, lo_x]), np.array([lo_y, lo_y]), np.array([hi_x, lo_x]),
                           np.array([hi_y, lo_y]), x0, y0, x1, y1)
    target = shapely.box(x0, y0, x1, y1)
    near = shapely.envelope(shapely.multipoints([(lo_x, lo_y), (hi_x, hi_y)]))  # a box, segment or point
    assert abs(got[0] - shapely.distance(near, target) ** 2) <= 1e-9
    assert abs(got[1] - shapely.distance(Point(lo_x, lo_y), target) ** 2) <= 1e-9


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 300), st.integers(1, 20))
def test_unique_rows_are_numpys_unique_rows(seed: int, n: int, distinct: int) -> None:
    """``unique_rows`` against ``np.unique(axis=0)``: the same rows in the same order, on rounded scan hits
    with many repeats, equal ``x`` with different ``y``, and signed zeros (equal to 0.0, kept as 0.0)."""
    rng = np.random.default_rng(seed)
    pool = np.round(rng.normal(size=(distinct, 2)), 4)
    pool[: distinct // 3, 0] = pool[0, 0]  # equal x, different y
    if distinct > 2:
        pool[1] = [-0.0, 0.0]
        pool[2] = [0.0, -0.0]
    pts = pool[rng.integers(0, distinct, n)]
    got, want = unique_rows(pts), np.unique(pts, axis=0).reshape(-1, 2)
    assert got.shape == want.shape and np.array_equal(got, want)
    assert not np.any(np.signbit(got) & (got == 0))
