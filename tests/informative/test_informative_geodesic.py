"""Geodesic seeds of the tree (issue 18): the rules every seeded plan keeps, checked with shapely directly."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point

from rip_opt.informative import InformativeTreePlanner, evaluate_path
from rip_opt.informative import planner as planner_module
from rip_opt.informative.geodesic import pursue, seed_paths
from rip_opt.informative.hard_instances import hard_instance
from rip_opt.informative.model import build_world, object_disks
from rip_opt.world import FreeSpace, PolygonObstacle, Workspace


def _clearance_ok(path: np.ndarray, obstacles: list, boundary, radius: float) -> bool:
    """Every segment (and waypoint) keeps the robot's disk off every obstacle and inside the boundary —
    judged on the exact geometries, not on the planner's polygonal free space."""
    for a, b in itertools.pairwise(path):
        seg = LineString([a, b]) if not np.array_equal(a, b) else Point(*a)
        if any(seg.distance(o) < radius * (1 - 1e-6) for o in obstacles):
            return False
        if boundary.exterior.distance(seg) < radius * (1 - 1e-6) or not boundary.contains(seg):
            return False
    return True


def _check_rules(path: np.ndarray, step: float, obstacles: list, boundary, radius: float) -> None:
    moves = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(moves <= step * (1 + 1e-9)), moves.max()
    assert _clearance_ok(path, obstacles, boundary, radius)


def test_pursuit_in_an_open_room_takes_the_fewest_moves() -> None:
    """No obstacle: a straight polyline of length L takes ⌈L/δ⌉ moves, each ≤ δ, ending at its end."""
    ws = Workspace(((0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (0.0, 6.0)), ())
    free = ws.free_space(0.2)
    for length in (0.3, 1.0, 2.26, 4.9):
        line = np.array([[1.0, 1.0], [1.0 + length * 0.8, 1.0 + length * 0.6]])
        path = pursue(line, free, 0.5)
        assert path is not None
        assert path.shape[0] - 1 == math.ceil(length / 0.5 - 1e-9)
        np.testing.assert_allclose(path[-1], line[-1], atol=1e-12)
        assert np.all(np.hypot(*np.diff(path, axis=0).T) <= 0.5 * (1 + 1e-12))


def test_pursuit_around_a_wall_is_no_longer_than_needed() -> None:
    """A wall between start (1, 1) and the object (5, 1): every seed goes around it with moves ≤ δ, clear of
    the wall.  The direct seed (start → best viewpoint, here the object's own position: no object disk is
    given) takes between ⌈L⁻/δ⌉ and ⌈L⁺/δ⌉ moves: L⁻ = 2·|(1, 1) − (3, 3.2)| (every path crosses x = 3 at
    y ≥ 3.2, the wall's top plus r) and L⁺ the length of the free polyline (1, 1) → (2.65, 3.25) →
    (3.35, 3.25) → (5, 1) (each of its segments keeps 0.25 m > r from the wall)."""
    wall = shapely.box(2.9, 0.0, 3.1, 3.0)
    ws = Workspace(((0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0)),
                   (PolygonObstacle("w", tuple(wall.exterior.coords)[:-1]),))
    free = ws.free_space(0.2)
    start, goal = np.array([1.0, 1.0]), np.array([5.0, 1.0])
    paths = seed_paths(free, start, goal, 0.5, [wall], 0.5)
    assert paths
    for path in paths:
        _check_rules(path, 0.5, [wall], ws.boundary_geometry, 0.2)
    direct = paths[0]
    assert np.hypot(*(direct[-1] - goal)) < 0.01
    lower = 2 * np.hypot(2.0, 2.2)
    upper = 2 * np.hypot(1.65, 2.25) + 0.7
    assert math.ceil(lower / 0.5) <= direct.shape[0] - 1 <= math.ceil(upper / 0.5)


@pytest.mark.parametrize("seed", [2, 9, 13, 20])
def test_seed_paths_keep_the_rules_on_hard_instances(seed: int) -> None:
    """Every seed: moves ≤ step; the robot's disk clear of the walls, of the object disks and of the boundary."""
    inst = hard_instance(seed)
    world = build_world(inst.workspace, (), inst.robot_radius, inst.belief, inst.object_radii, 0, True)
    others = [inst.belief.mean[j] for j in range(1, inst.n_objects)]
    paths = seed_paths(world.tree_space, inst.start, inst.belief.mean[0], inst.camera.sensing_range,
                       world.obstacle_geometries, inst.params.step, others=others)
    assert paths
    obstacles = [o.geometry for o in inst.workspace.obstacles] + object_disks(inst.belief, inst.object_radii)
    for path in paths:
        np.testing.assert_array_equal(path[0], inst.start)
        _check_rules(path, inst.params.step, obstacles, inst.workspace.boundary_geometry, inst.robot_radius)


def test_seeds_close_the_certified_gap_on_a_wall_gap_instance() -> None:
    """Hard instance 9: the 16-heading tree alone stays ~19 % above the bound (it reaches the view through
    the wall gap a move late); with the geodesic seeds the plan is within 5 % of the certified bound.
    The returned plan keeps every rule: exact cost, moves ≤ step, collision-free, never below the bound."""
    inst = hard_instance(9)
    obstacles = [o.geometry for o in inst.workspace.obstacles] + object_disks(inst.belief, inst.object_radii)
    gaps = {}
    for seeds in (False, True):
        params = dataclasses.replace(inst.params, geodesic_seeds=seeds)
        planner = InformativeTreePlanner(inst.workspace, inst.camera, params, robot_radius=inst.robot_radius,
                                         object_radii=inst.object_radii)
        plan = planner.plan(inst.start, inst.belief, inst.target, seed=9)
        assert plan.succeeded
        world = build_world(inst.workspace, (), inst.robot_radius, inst.belief, inst.object_radii, 0, True)
        score = evaluate_path(plan.waypoints, inst.belief, 0, inst.camera, world.sight)
        assert score.cost == pytest.approx(plan.cost, rel=1e-12)
        assert score.dets[-1] <= inst.params.epsilon
        _check_rules(plan.waypoints, inst.params.step, obstacles, inst.workspace.boundary_geometry,
                     inst.robot_radius)
        assert plan.cost >= plan.lower_bound
        gaps[seeds] = plan.cost / plan.lower_bound
    assert gaps[False] > 1.1
    assert gaps[True] <= 1.05


def test_graft_refuses_moves_that_break_the_rules(monkeypatch: pytest.MonkeyPatch) -> None:
    """Seeds with a move longer than the step, or one through a wall, are cut where they break the rules:
    the plan never contains such a move."""
    inst = hard_instance(9)
    x0 = inst.start
    wall = inst.workspace.obstacles[0].geometry
    through = np.array(shapely.get_coordinates(wall.centroid))[0]

    def bad_seeds(*args: object, **kwargs: object) -> list[np.ndarray]:
        east = np.array([1.0, 0.0])
        long_move = np.array([x0, x0 + 0.3 * east, x0 + 1.3 * east, x0 + 1.6 * east])
        into_wall = np.vstack([x0, x0 + 0.45 * (through - x0) / np.hypot(*(through - x0)), through])
        return [long_move, into_wall]

    monkeypatch.setattr(planner_module, "seed_paths", bad_seeds)
    params = dataclasses.replace(inst.params, escalate_gap=1.0)
    planner = InformativeTreePlanner(inst.workspace, inst.camera, params, robot_radius=inst.robot_radius,
                                     object_radii=inst.object_radii)
    plan = planner.plan(inst.start, inst.belief, inst.target, seed=3, return_tree=True)
    tree = plan.tree
    assert tree is not None
    moves = np.hypot(*(tree.positions[1:] - tree.positions[tree.parents[1:]]).T)
    assert np.all(moves <= inst.params.step * (1 + 1e-9))
    obstacles = [o.geometry for o in inst.workspace.obstacles] + object_disks(inst.belief, inst.object_radii)
    _check_rules(plan.waypoints, inst.params.step, obstacles, inst.workspace.boundary_geometry, inst.robot_radius)
    free = FreeSpace(inst.workspace.boundary_geometry, obstacles, inst.robot_radius)
    assert not bool(free.contains(through[None, :])[0])
    assert not np.any(np.all(np.isclose(tree.positions, through), axis=1))


@pytest.mark.parametrize("seed", [0, 1, 5, 8])
def test_forced_seeds_keep_exact_costs_and_the_bound(seed: int) -> None:
    """Seeds grafted on every call (``escalate_gap = 1``): each tree node's cost is the exact model cost of its
    branch (re-scored from scratch with evaluate_path, off-lattice moves included), every tree move is at most
    the step, and the plan keeps the rules and costs at least the certified bound."""
    inst = hard_instance(seed)
    params = dataclasses.replace(inst.params, escalate_gap=1.0, gap_tolerance=0.0, max_iterations=300,
                                 escalation_rounds=1)
    planner = InformativeTreePlanner(inst.workspace, inst.camera, params, robot_radius=inst.robot_radius,
                                     object_radii=inst.object_radii)
    plan = planner.plan(inst.start, inst.belief, inst.target, seed=seed, return_tree=True)
    tree = plan.tree
    assert tree is not None and plan.localised
    world = build_world(inst.workspace, (), inst.robot_radius, inst.belief, inst.object_radii, 0, True)
    moves = np.hypot(*(tree.positions[1:] - tree.positions[tree.parents[1:]]).T)
    assert np.all(moves <= inst.params.step * (1 + 1e-9))
    lattice = np.isclose(moves, inst.params.step, rtol=1e-9) | (moves == 0)
    assert not np.all(lattice), "no seeded (off-lattice) move in the tree"
    rng = np.random.default_rng(seed)
    off = np.flatnonzero(~lattice) + 1
    for node in np.concatenate([rng.choice(off, size=min(10, off.size), replace=False),
                                rng.integers(1, tree.positions.shape[0], size=10)]):
        chain = [int(node)]
        while tree.parents[chain[-1]] >= 0:
            chain.append(int(tree.parents[chain[-1]]))
        path = tree.positions[chain[::-1]]
        score = evaluate_path(path, inst.belief, 0, inst.camera, world.sight)
        assert score.cost == pytest.approx(tree.costs[node], rel=1e-9)
        assert score.dets[-1] == pytest.approx(tree.dets[node], rel=1e-9)
    obstacles = [o.geometry for o in inst.workspace.obstacles] + object_disks(inst.belief, inst.object_radii)
    _check_rules(plan.waypoints, inst.params.step, obstacles, inst.workspace.boundary_geometry, inst.robot_radius)
    assert plan.cost >= plan.lower_bound * (1 - 1e-12)
