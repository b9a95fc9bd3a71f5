"""The chord tube and the tightened bound (issue 18) against real paths: random collision-free paths with
moves ≤ step, the planner's own plans (tree and refined), and the plain bound."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from random_paths import random_free_path

from rip_opt.informative import InformativeTreePlanner
from rip_opt.informative.hard_instances import hard_instance, refined_or_tree
from rip_opt.informative.lower_bound import BoundModel
from rip_opt.informative.model import build_world

TOLERANCE = 1e-7


def _model(seed: int) -> tuple[object, BoundModel, object]:
    inst = hard_instance(seed)
    world = build_world(inst.workspace, (), inst.robot_radius, inst.belief, inst.object_radii, 0, True)
    model = BoundModel(world, inst.workspace.boundary_geometry, inst.start, inst.belief, 0, inst.camera,
                       inst.params.step)
    return inst, model, world


def _inside(region, point: np.ndarray) -> bool:
    return bool(region.buffer(TOLERANCE).covers(shapely.Point(*point)))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 23), path_seed=st.integers(0, 10_000), moves=st.integers(2, 7))
def test_tube_holds_every_random_path(seed: int, path_seed: int, moves: int) -> None:
    """For a random path with moves ≤ step and S a small disk round its end, every waypoint w(k) lies in T_k."""
    inst, model, world = _model(seed)
    path = random_free_path(np.random.default_rng(path_seed), inst.start, world.tree_space, model.step, moves,
                            drift=0.7, shortest=0.2)
    target = shapely.Point(*path[-1]).buffer(0.05).intersection(model.free0)
    tube = model.tube(target, moves, cell=0.04)
    assert tube.complete and not tube.certified_empty, (seed, path_seed)
    for k in range(1, moves + 1):
        assert _inside(tube.sets[k - 1], path[k]), (seed, path_seed, k)


def _first_reading(plan, camera, means, sight) -> int:
    seen = camera.visibility(np.asarray(plan.waypoints), means, sight)[:, 0]
    return int(np.flatnonzero(seen)[0])


@pytest.mark.parametrize("seed", [8, 15, 23])
def test_tightened_bound_certifies_the_wall_end_instances(seed: int) -> None:
    """On the three instances where the plain bound was the loose side: the tightened bound is ≥ the plain one,
    ≤ the tree's and the refined plan's cost, the gap is ≤ 1.05, and the planner's own paths lie in the tube of
    their first reading of the target (and read it no earlier than the first step the tube allows)."""
    inst, model, world = _model(seed)
    plain = model.bound(inst.params.epsilon)
    tight = model.tighten(inst.params.epsilon)
    assert tight.value > plain.value
    planner = InformativeTreePlanner(inst.workspace, inst.camera, inst.params, robot_radius=inst.robot_radius,
                                     object_radii=inst.object_radii)
    plan = planner.plan(inst.start, inst.belief, inst.target, seed=seed)
    refined, _ = refined_or_tree(planner, plan, inst.belief)
    assert plan.lower_bound == pytest.approx(tight.value, rel=1e-12)
    for p in (plan, refined):
        assert tight.value <= p.cost * (1 + 1e-9)
        assert p.cost / tight.value <= 1.05
        moves = np.hypot(*np.diff(np.asarray(p.waypoints), axis=0).T)
        assert np.all(moves <= model.step * (1 + 1e-6))  # IPOPT meets the step bound to its tolerance
        m = _first_reading(p, inst.camera, inst.belief.mean, world.sight)
        tube = model.tube(model.viewpoints[0], m, cell=0.02)
        assert tube.complete and not tube.certified_empty
        for k in range(1, m + 1):
            assert _inside(tube.sets[k - 1], np.asarray(p.waypoints)[k]), (seed, p.source, k)
        earlier = model.tube(model.viewpoints[0], m - 1, cell=0.02)
        assert earlier.complete


def test_an_empty_tube_only_where_the_plain_reach_allows_a_reading() -> None:
    """Hard instance 15: the plain bound lets the target be read after 5 moves; the tube proves no path of 5 moves
    does it, while a path of 6 does (the planner's); the caps of an all-infinite table leave the bound as it is."""
    inst, model, _ = _model(15)
    plain = model.bound(inst.params.epsilon)
    first = int(np.flatnonzero(plain.readings[1:, 0] > 0)[0]) + 1
    assert first == 5
    assert model.tube(model.viewpoints[0], 5, cell=0.02).certified_empty
    assert not model.tube(model.viewpoints[0], 6, cell=0.04).certified_empty
    same = model.bound(inst.params.epsilon, caps=np.full((8, inst.belief.n_objects), math.inf))
    assert same.value == plain.value and same.horizon == plain.horizon


def test_without_obstacles_there_is_nothing_to_tighten() -> None:
    """An open room has no domain D (no wall to wrap): the tightened bound is the plain one."""
    from rip_opt.belief import Belief, Camera
    from rip_opt.world import Workspace

    ws = Workspace(((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)), ())
    belief = Belief(("m0",), np.array([[4.0, 2.0]]), 0.2 * np.eye(2))
    camera = Camera(1.5, 0.05, 0.1)
    world = build_world(ws, (), 0.2, belief, {"m0": 0.1}, 0, True)
    model = BoundModel(world, ws.boundary_geometry, np.array([0.6, 2.0]), belief, 0, camera, 0.5)
    eps = 1e-4
    assert model.tighten(eps).value == model.bound(eps).value
    assert not model.tube(model.viewpoints[0], 3).complete


def _l_world():
    """A room with an L-shaped bench (non-convex) between the start and the object."""
    from rip_opt.belief import Belief, Camera
    from rip_opt.world import PolygonObstacle, Workspace

    bench = PolygonObstacle("bench", ((2.0, 0.8), (2.3, 0.8), (2.3, 2.9), (3.4, 2.9), (3.4, 3.2), (2.0, 3.2)))
    ws = Workspace(((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)), (bench,))
    belief = Belief(("m0",), np.array([[4.2, 1.6]]), 0.15 * np.eye(2))
    camera = Camera(1.6, 0.05, 0.1)
    world = build_world(ws, (), 0.2, belief, {"m0": 0.1}, 0, True)
    return ws, belief, camera, world


def test_convex_pieces_lie_inside_and_cover_a_non_convex_blocker() -> None:
    """Each piece is convex and inside the grown L-shaped bench, and together they cover it."""
    from rip_opt.informative.chord_reach import convex_pieces

    ws, belief, camera, world = _l_world()
    model = BoundModel(world, ws.boundary_geometry, np.array([0.8, 1.6]), belief, 0, camera, 0.5)
    blocker = model.domain.blockers[0]
    assert not model.domain.convex[0]
    pieces = convex_pieces(blocker)
    assert len(pieces) >= 2
    for piece in pieces:
        assert piece.convex_hull.area <= piece.area * (1 + 1e-9)
        assert blocker.buffer(1e-9).covers(piece)
    assert shapely.union_all(pieces).symmetric_difference(blocker).area <= 1e-9 * blocker.area


@settings(max_examples=15, deadline=None)
@given(path_seed=st.integers(0, 10_000), moves=st.integers(2, 8))
def test_tube_holds_random_paths_round_a_non_convex_blocker(path_seed: int, moves: int) -> None:
    """Random paths with moves ≤ step in the L-bench room lie in the tube of a small disk round their end."""
    ws, belief, camera, world = _l_world()
    start = np.array([0.8, 1.6])
    model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, 0.5)
    path = random_free_path(np.random.default_rng(path_seed), start, world.tree_space, 0.5, moves, drift=0.7,
                            shortest=0.2)
    target = shapely.Point(*path[-1]).buffer(0.05).intersection(model.free0)
    tube = model.tube(target, moves, cell=0.04)
    assert tube.complete and not tube.certified_empty
    for k in range(1, moves + 1):
        assert _inside(tube.sets[k - 1], path[k]), (path_seed, k)


def test_bad_tube_and_bound_inputs_raise_planning_errors() -> None:
    """Fewer than one move, a cell side that is not positive and finite, a negative horizon cap and a start inside
    a wall are refused with our own error, not answered with a false certificate or a numpy crash."""
    from rip_opt.errors import PlanningError

    inst, model, world = _model(15)
    target = model.viewpoints[0]
    for moves in (0, -2):
        with pytest.raises(PlanningError, match="at least one move"):
            model.tube(target, moves)
    for cell in (0.0, -0.04, math.nan, math.inf):
        with pytest.raises(PlanningError, match="cell side"):
            model.tube(target, 3, cell=cell)
    with pytest.raises(PlanningError, match="max_depth"):
        model.bound(inst.params.epsilon, max_depth=-1)
    with pytest.raises(PlanningError, match="max_seconds"):
        model.tighten(inst.params.epsilon, max_seconds=0.0)
    inside = np.asarray(inst.workspace.obstacles[0].geometry.centroid.coords[0])
    with pytest.raises(PlanningError, match="not in free space"):
        BoundModel(world, inst.workspace.boundary_geometry, inside, inst.belief, 0, inst.camera, inst.params.step)
    with pytest.raises(PlanningError, match="finite start"):
        BoundModel(world, inst.workspace.boundary_geometry, np.array([math.nan, 1.0]), inst.belief, 0, inst.camera,
                   inst.params.step)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_clipped_cells_are_the_boxes_cut_by_the_region(seed: int) -> None:
    """The near cells: every non-empty ``box ∩ region`` (GEOS's overlay of each box as the reference), the
    covered boxes kept whole; the same union and the same count."""
    from rip_opt.informative.chord_reach import _clip_boxes

    rng = np.random.default_rng(seed)
    region = shapely.union_all([shapely.Point(*rng.uniform(0, 2, 2)).buffer(rng.uniform(0.1, 0.6))
                                for _ in range(4)])
    xs, ys = np.meshgrid(np.arange(-0.5, 2.5, 0.1), np.arange(-0.5, 2.5, 0.1), indexing="ij")
    boxes = shapely.box(xs.ravel(), ys.ravel(), xs.ravel() + 0.1, ys.ravel() + 0.1)
    reference = shapely.intersection(boxes, region)
    reference = reference[~shapely.is_empty(reference)]
    cells = _clip_boxes(boxes, region)
    assert cells.size == reference.size
    assert shapely.union_all(cells).symmetric_difference(shapely.union_all(reference)).area < 1e-12
    assert abs(float(np.sum(shapely.area(cells))) - float(np.sum(shapely.area(reference)))) < 1e-12


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_umbra_groups_lie_in_every_true_shadow(seed: int) -> None:
    """The cells' umbrae (the first shadow pentagon clipped by the tangent rays and chords of the others): every
    sampled point of one is hidden from each of the group's points by the blocker (the segment meets it), and
    the full intersection of the pentagons lies inside it."""
    from rip_opt.informative.chord_reach import _intersect_groups, _shadows

    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 8))))
    ring = rng.uniform(0.2, 0.8) * np.c_[np.cos(angles), np.sin(angles)]
    blocker = shapely.Polygon(ring)
    corners = rng.uniform(-2.5, 2.5, (6, 2))
    points = np.repeat(corners, 4, axis=0) + np.tile(np.array([[0, 0], [0.04, 0], [0.04, 0.04], [0, 0.04]]), (6, 1))
    owner = np.repeat(np.arange(6), 4)
    outside = np.asarray(shapely.distance(blocker, shapely.points(points)), dtype=float) > 1e-6
    points, owner = points[outside], owner[outside]
    if points.shape[0] == 0:
        return
    pentagons = _shadows(points, ring, 12.0)
    who, umbrae = _intersect_groups(pentagons, owner)
    for g, umbra in zip(who.tolist(), umbrae.tolist(), strict=True):
        group = points[owner == g]
        full = shapely.intersection_all(shapely.polygons(pentagons[owner == g]))
        if umbra is None:
            assert full.area <= 1e-12
            continue
        assert full.difference(umbra.buffer(1e-9)).area <= 1e-12
        x0, y0, x1, y1 = umbra.bounds
        samples = rng.uniform((x0, y0), (x1, y1), (200, 2))
        inside = samples[shapely.contains_xy(umbra.buffer(-1e-6), samples[:, 0], samples[:, 1])]
        for z in inside[:40]:
            for q in group:
                assert shapely.LineString([q, z]).intersects(blocker), (g, q.tolist(), z.tolist())
