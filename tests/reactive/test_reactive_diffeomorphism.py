"""The diffeomorphism h: identity outside collars, Jacobian against finite differences, orientation,
boundaries onto disks, images in the model free space; decomposition and parameter validation."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon, box

from rip_opt.errors import GeometryError, ParameterError
from rip_opt.params.controller import ControllerParams, DiffeoParams
from rip_opt.reactive.diffeomorphism import DiffeomorphismCache, build_diffeomorphism
from rip_opt.reactive.polygon_decomposition import build_piece_tree, convex_decomposition
from rip_opt.reactive.random_worlds import random_world, star_polygon

SEEDS = range(6)


def _free_points(diffeo, workspace, rng, n, min_clearance=1e-3):
    blocked = shapely.unary_union(diffeo.mapped_geometry)
    free = Polygon(diffeo.free_workspace)
    pts: list[np.ndarray] = []
    x0, y0, x1, y1 = workspace.bounds
    while len(pts) < n:
        q = rng.uniform([x0, y0], [x1, y1])
        p = Point(q)
        if free.contains(p) and blocked.distance(p) > min_clearance and not blocked.contains(p):
            pts.append(q)
    return np.array(pts)


def _collars(diffeo):
    return [Polygon(m.collar) for poly in diffeo.polygons for m in poly.maps]


@pytest.mark.parametrize("seed", SEEDS)
def test_identity_outside_every_collar(seed):
    w = random_world(seed)
    d = build_diffeomorphism(w.workspace, w.familiar, w.robot_radius)
    collars = shapely.unary_union(_collars(d))
    rng = np.random.default_rng(100 + seed)
    pts = _free_points(d, w.workspace, rng, 300)
    outside = [q for q in pts if not collars.buffer(1e-9).contains(Point(q))]
    assert len(outside) > 50
    for q in outside:
        jet = d.evaluate(q)
        assert np.array_equal(jet.h, q)
        assert np.array_equal(jet.jacobian, np.eye(2))
        assert not jet.hessian.any()


@pytest.mark.parametrize("seed", SEEDS)
def test_jacobian_and_its_derivative_match_central_differences(seed):
    w = random_world(seed)
    d = build_diffeomorphism(w.workspace, w.familiar, w.robot_radius)
    rng = np.random.default_rng(200 + seed)
    collars = shapely.unary_union(_collars(d))
    # concentrate the samples inside the collars, where h is not the identity
    pts = [q for q in _free_points(d, w.workspace, rng, 2000, min_clearance=0.01)
           if collars.contains(Point(q))][:120]
    assert len(pts) > 40
    e = 1e-6
    worst_j = worst_h = 0.0
    for q in pts:
        jet = d.evaluate(q)
        jfd = np.zeros((2, 2))
        hfd = np.zeros((2, 2, 2))
        for k in range(2):
            dq = np.zeros(2)
            dq[k] = e
            a, b = d.evaluate(q + dq), d.evaluate(q - dq)
            jfd[:, k] = (a.h - b.h) / (2 * e)
            hfd[:, :, k] = (a.jacobian - b.jacobian) / (2 * e)
        rel_j = float(np.linalg.norm(jfd - jet.jacobian) / np.linalg.norm(jet.jacobian))
        rel_h = float(np.linalg.norm(hfd - jet.hessian)) / max(1.0, float(np.linalg.norm(jet.hessian)))
        worst_j = max(worst_j, rel_j)
        worst_h = max(worst_h, rel_h)
        assert np.linalg.det(jet.jacobian) > 0
    assert worst_j <= 1e-5
    assert worst_h <= 1e-4


@pytest.mark.parametrize("seed", SEEDS)
def test_boundaries_map_onto_disks_and_images_lie_in_model_free_space(seed):
    w = random_world(seed, wall_probability=1.0)
    d = build_diffeomorphism(w.workspace, w.familiar, w.robot_radius)
    assert any(p.touches_boundary for p in d.polygons)
    free = Polygon(d.free_workspace)
    for poly in d.polygons:
        ring = poly.polygon.exterior
        pts = np.array([ring.interpolate(s, normalized=True).coords[0] for s in np.linspace(0, 1, 400)])
        # Where a collar's edge meets the polygon (the ends of a shared edge) both switches vanish and
        # sigma is singular: within a few millimetres the rounding of beta (1e-16) decides the
        # value, so those boundary points are left out.
        corners = np.array([m.inner[k] for m in poly.maps if m.kind == 1 for k in (0, 2)]).reshape(-1, 2)
        if len(corners):
            far = np.min(np.linalg.norm(pts[:, None] - corners[None], axis=2), axis=1) > 0.01
            pts = pts[far]
        img = d.map_points(pts)
        if poly.disk_center is not None:
            err = np.abs(np.linalg.norm(img - poly.disk_center, axis=1) - poly.disk_radius)
            assert err.max() <= 1e-6
        else:
            dist = shapely.distance(shapely.points(img), free.exterior)
            assert dist.max() <= 1e-6
    centers, radii = d.model_disks
    rng = np.random.default_rng(300 + seed)
    img = d.map_points(_free_points(d, w.workspace, rng, 300))
    assert np.all(shapely.contains_xy(free.buffer(1e-9), img[:, 0], img[:, 1]))
    for c, r in zip(centers, radii, strict=True):
        assert np.all(np.linalg.norm(img - c, axis=1) > r)


def test_nonconvex_workspace_pocket_is_purged_into_the_hull():
    ws = Polygon([(0, 0), (10, 0), (10, 10), (6, 10), (6, 7), (4, 7), (4, 10), (0, 10)])
    d = build_diffeomorphism(ws, [box(2, 2, 3, 3)], 0.2)
    assert sum(p.touches_boundary for p in d.polygons) == 1
    pocket = next(p for p in d.polygons if p.touches_boundary)
    ring = pocket.polygon.exterior
    pts = np.array([ring.interpolate(s, normalized=True).coords[0] for s in np.linspace(0, 1, 200)])
    dist = shapely.distance(shapely.points(d.map_points(pts)), Polygon(d.free_workspace).exterior)
    assert dist.max() <= 1e-6


def test_overlapping_mapped_polygons_are_unioned():
    d = build_diffeomorphism(box(0, 0, 10, 10), [box(3, 3, 5, 4), box(4.5, 3.5, 5.5, 6)], 0.1)
    assert len(d.polygons) == 1
    assert len(d.polygons[0].maps) >= 2


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(4, 12))
def test_convex_decomposition_tiles_the_polygon(seed, n):
    rng = np.random.default_rng(seed)
    poly = star_polygon(rng, np.zeros(2), 1.0, n)
    pieces = convex_decomposition(poly)
    total = sum(Polygon(p).area for p in pieces)
    assert total == pytest.approx(poly.area, rel=1e-9)
    assert shapely.unary_union([Polygon(p) for p in pieces]).symmetric_difference(poly).area < 1e-9
    for p in pieces:
        assert Polygon(p).convex_hull.area == pytest.approx(Polygon(p).area, rel=1e-9)
    tree = build_piece_tree(pieces)
    assert tree.purge_order[-1] == tree.root
    for k, piece in enumerate(tree.pieces):
        if k == tree.root:
            continue
        position = tree.purge_order.index
        assert position(k) < position(piece.parent)  # leaves first
        edge = piece.shared_edge
        assert edge is not None
        parent = tree.pieces[piece.parent].polygon
        assert parent.exterior.distance(Point(edge[0])) < 1e-9
        assert parent.exterior.distance(Point(edge[1])) < 1e-9


def test_parameters_are_validated():
    with pytest.raises(ParameterError):
        DiffeoParams(p=0.5)
    with pytest.raises(ParameterError):
        DiffeoParams(mu_1=0.0)
    with pytest.raises(ParameterError):
        ControllerParams(varepsilon=-1.0)
    assert ControllerParams().diffeo == DiffeoParams()
    with pytest.raises(GeometryError):
        build_diffeomorphism(box(0, 0, 1, 1), [Polygon([(0, 0), (1, 1), (1, 0), (0, 1)])], 0.1)
    with pytest.raises(GeometryError):
        build_diffeomorphism(box(0, 0, 1, 1), [], -0.1)


def test_cache_rebuilds_only_when_the_map_changes():
    cache = DiffeomorphismCache()
    ws = box(0, 0, 10, 10)
    obstacles = [box(2, 2, 3, 3)]
    prm = DiffeoParams()
    a = cache.get(ws, obstacles, 0.2, prm)
    b = cache.get(ws, [box(2, 2, 3, 3)], 0.2, prm)
    assert a is b and cache.builds == 1
    c = cache.get(ws, [*obstacles, box(6, 6, 7, 7)], 0.2, prm)
    assert c is not a and cache.builds == 1 and cache.updates == 1  # updated from a, not rebuilt
    assert len(c.polygons) == 2
