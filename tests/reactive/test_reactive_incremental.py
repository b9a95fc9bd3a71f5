"""The incremental update of the diffeomorphism (issue 31) against a full rebuild of the same map.

Independent reference: :func:`build_diffeomorphism` on the new set of mapped polygons, built from
nothing.  The update must give the same ``h``, ``Dh`` and ``D²h`` (to 1e-9; by construction bit for
bit) on random worlds, for random sequences of polygons recognised one or a few at a time — polygons
that overlap an existing one and merge with it, walls and boxes standing on the boundary, and now and
then a polygon that leaves the map.  The box culling of the collar conflicts must change no collar, and
the controller must give the same command with the incremental cache as with a full rebuild.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely import affinity
from shapely.geometry import Polygon, box

from rip_opt.errors import GeometryError
from rip_opt.params.controller import DiffeoParams
from rip_opt.reactive import diffeomorphism as dm
from rip_opt.reactive.controller import ReactiveController
from rip_opt.reactive.diffeomorphism import DiffeomorphismCache, build_diffeomorphism, update_diffeomorphism
from rip_opt.reactive.random_worlds import random_world
from rip_opt.reactive.sensed import SensedWorld


def _probe_points(diffeo: dm.Diffeomorphism, size: float, rng: np.random.Generator) -> np.ndarray:
    """Uniform points plus points in every collar's box (where h is not the identity)."""
    pts = [rng.uniform(0.0, size, (150, 2))]
    for poly in diffeo.polygons:
        for m in poly.maps:
            x0, y0, x1, y1 = m.collar_box
            pts.append(rng.uniform([x0, y0], [x1, y1], (8, 2)))
    return np.vstack(pts)


def _assert_same_map(full: dm.Diffeomorphism, inc: dm.Diffeomorphism, pts: np.ndarray) -> None:
    assert len(full.polygons) == len(inc.polygons)
    for a, b in zip(full.polygons, inc.polygons, strict=True):
        assert len(a.maps) == len(b.maps)
        for ma, mb in zip(a.maps, b.maps, strict=True):
            assert np.array_equal(ma.collar, mb.collar) and np.array_equal(ma.inner, mb.inner)
    for q in pts:
        ja, jb = full.evaluate(q), inc.evaluate(q)
        np.testing.assert_allclose(jb.h, ja.h, rtol=0, atol=1e-9)
        np.testing.assert_allclose(jb.jacobian, ja.jacobian, rtol=0, atol=1e-9)
        np.testing.assert_allclose(jb.hessian, ja.hessian, rtol=0, atol=1e-9)
        assert np.array_equal(ja.h, jb.h) and np.array_equal(ja.jacobian, jb.jacobian)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), data=st.data())
def test_incremental_update_equals_a_full_rebuild(seed: int, data: st.DataObject) -> None:
    try:
        w = random_world(seed, n_polygons=5, n_convex=0, wall_probability=0.7)
    except GeometryError:  # this seed's draws do not fit five polygons: not a case of this test
        assume(False)
    size = float(w.workspace.bounds[2])
    rng = np.random.default_rng(seed)
    pool = list(w.familiar)
    for k in data.draw(st.lists(st.integers(0, len(pool) - 1), max_size=2), label="merge with"):
        # a copy shifted by less than its size overlaps the original: the two become one mapped polygon
        pool.append(affinity.translate(pool[k], *rng.uniform(-0.35, 0.35, 2)))
    if data.draw(st.booleans(), label="box on the boundary"):
        y0 = float(rng.uniform(1.0, size - 1.5))
        pool.append(box(0.0, y0, 0.35, y0 + 0.4))
    order = data.draw(st.permutations(range(len(pool))), label="order")
    n0 = data.draw(st.integers(0, len(pool) - 1), label="mapped at first")
    current = [pool[i] for i in order[:n0]]
    rest = list(order[n0:])
    previous = build_diffeomorphism(w.workspace, current, w.robot_radius)
    while rest:
        k = data.draw(st.integers(1, 3), label="recognised at once")
        current = current + [pool[i] for i in rest[:k]]
        rest = rest[k:]
        if current and data.draw(st.integers(0, 5), label="remove one") == 0:
            current.pop(data.draw(st.integers(0, len(current) - 1), label="removed"))
        try:
            full = build_diffeomorphism(w.workspace, current, w.robot_radius)
        except GeometryError:
            with pytest.raises(GeometryError):
                update_diffeomorphism(previous, current)
            return
        inc = update_diffeomorphism(previous, current)
        _assert_same_map(full, inc, _probe_points(full, size, rng))
        previous = inc


def test_an_update_keeps_the_polygons_it_does_not_touch() -> None:
    w = random_world(4, size=20.0, n_polygons=16, n_convex=0, wall_probability=1.0)
    base = build_diffeomorphism(w.workspace, w.familiar[:-1], w.robot_radius)
    inc = update_diffeomorphism(base, w.familiar)
    kept = {id(p) for p in base.polygons} & {id(p) for p in inc.polygons}
    assert len(kept) >= len(base.polygons) - 3  # the far ones are the very same objects
    assert update_diffeomorphism(inc, list(reversed(w.familiar))) is inc  # same set: nothing to do
    _assert_same_map(build_diffeomorphism(w.workspace, w.familiar, w.robot_radius), inc,
                     _probe_points(inc, 20.0, np.random.default_rng(4)))


@pytest.mark.parametrize("seed", range(4))
def test_box_culling_changes_no_collar(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every collar is cut by the pieces whose boxes meet its box only; cutting it by every piece (the
    loop before culling) gives the same arrays."""
    w = random_world(seed, size=16.0, n_polygons=12, n_convex=0, wall_probability=1.0)
    culled = build_diffeomorphism(w.workspace, w.familiar, w.robot_radius)
    monkeypatch.setattr(dm, "_overlapping", lambda boxes, b: np.ones(len(boxes), dtype=bool))
    every = build_diffeomorphism(w.workspace, w.familiar, w.robot_radius)
    for a, b in zip(culled.polygons, every.polygons, strict=True):
        for ma, mb in zip(a.maps, b.maps, strict=True):
            assert np.array_equal(ma.collar, mb.collar)


def test_the_cache_updates_from_its_last_map_of_the_same_frame() -> None:
    cache = DiffeomorphismCache()
    ws = box(0, 0, 10, 10)
    prm = DiffeoParams()
    a = cache.get(ws, [box(2, 2, 3, 3)], 0.2, prm)
    b = cache.get(ws, [box(2, 2, 3, 3)], 0.5, prm)  # another radius: its own build
    c = cache.get(ws, [box(2, 2, 3, 3), box(6, 6, 7, 7)], 0.2, prm)
    assert (cache.builds, cache.updates) == (2, 1)
    assert c.polygons[0] is a.polygons[0] and b.robot_radius == 0.5


def test_the_controller_commands_the_same_with_the_incremental_cache() -> None:
    """A robot driving while the map grows by one polygon per step: the command equals the one
    computed with a map rebuilt from nothing at every step."""
    w = random_world(7, size=16.0, n_polygons=8, n_convex=2, wall_probability=1.0)
    inc = ReactiveController(w.workspace, w.robot_radius, 0.5, 1.5, 3.0)
    ref = ReactiveController(w.workspace, w.robot_radius, 0.5, 1.5, 3.0)
    deformed = 0
    for k in range(len(w.familiar) + 1):
        sensed = SensedWorld(mapped_polygons=w.familiar[:k], convex_obstacles=w.convex)
        ref.cache = DiffeomorphismCache()  # a full build every step
        for j in range(k):  # beside each mapped polygon, inside its collar, and at the start
            ring = w.familiar[j].buffer(w.robot_radius + 0.35).exterior
            xy = np.array(ring.interpolate(0.1 * k + 0.3 * j, normalized=True).coords[0])
            for pose in (np.array([*xy, 0.7 * j]), np.array([*w.start, 0.3])):
                a = inc.step(pose, sensed, w.goal)
                b = ref.step(pose, sensed, w.goal)
                assert np.array_equal(a.command, b.command) and np.array_equal(a.nominal, b.nominal)
                assert np.array_equal(a.model_position, b.model_position)
                deformed += not np.array_equal(a.model_position, pose[:2])
    assert deformed >= len(w.familiar)  # the poses beside the polygons see h at work
    assert inc.cache.updates == len(w.familiar) - 1 and inc.cache.builds == 1


def test_updates_in_a_non_convex_workspace_merge_with_its_pockets() -> None:
    """The pockets of a non-convex workspace are mapped obstacles that never leave: a polygon that
    overlaps one merges with it, and the update still equals the full rebuild."""
    ws = Polygon([(0, 0), (10, 0), (10, 10), (6, 10), (6, 7), (4, 7), (4, 10), (0, 10)])
    seq = [box(2, 2, 3, 3), box(5.6, 6.2, 6.6, 6.9), box(7.5, 2, 8.5, 3.2)]  # the second meets the pocket
    previous = build_diffeomorphism(ws, [], 0.2)
    rng = np.random.default_rng(1)
    for k in range(1, len(seq) + 1):
        full = build_diffeomorphism(ws, seq[:k], 0.2)
        inc = update_diffeomorphism(previous, seq[:k])
        _assert_same_map(full, inc, _probe_points(full, 10.0, rng))
        previous = inc
    assert len(previous.polygons) == 3  # the second box and the pocket are one polygon
    back = update_diffeomorphism(previous, seq[:1])
    _assert_same_map(build_diffeomorphism(ws, seq[:1], 0.2), back, _probe_points(back, 10.0, rng))


def test_a_neighbour_whose_collar_meets_the_newcomer_is_cut_again() -> None:
    ws = box(0, 0, 10, 10)
    a, b = box(2, 2, 3, 3), box(3.6, 2, 4.6, 3)  # dilated by 0.2 they are 0.2 apart, less than varepsilon
    before = build_diffeomorphism(ws, [a], 0.2)
    inc = update_diffeomorphism(before, [a, b])
    full = build_diffeomorphism(ws, [a, b], 0.2)
    assert not np.array_equal(before.polygons[0].maps[0].collar, inc.polygons[0].maps[0].collar)
    _assert_same_map(full, inc, _probe_points(full, 10.0, np.random.default_rng(2)))
