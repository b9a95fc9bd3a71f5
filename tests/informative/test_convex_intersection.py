"""The batched intersection of convex polygons against GEOS's overlay (shapely), pair by pair: the same
area and vertices within 10⁻⁹ m (Hausdorff distance)."""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from rip_opt.informative.chord_reach import _shadows
from rip_opt.informative.convex_intersection import intersect_convex_groups, orientation


def _convex(rng: np.random.Generator, sides: int, clockwise: bool) -> np.ndarray:
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, sides))
    ring = rng.uniform(0.3, 1.2) * np.c_[np.cos(angles), np.sin(angles)] + rng.uniform(-1.0, 1.0, 2)
    return ring[::-1] if clockwise else ring


def _reference(polygons: np.ndarray) -> shapely.Geometry:
    shapes = shapely.polygons(polygons)
    acc = shapes[0]
    for shape in shapes[1:]:
        acc = shapely.intersection(acc, shape)
    return acc


def _check(polygons: np.ndarray, starts: np.ndarray, lengths: np.ndarray) -> None:
    mine = intersect_convex_groups(polygons, starts, lengths)
    for g, (start, length) in enumerate(zip(starts.tolist(), lengths.tolist(), strict=True)):
        ref = _reference(polygons[start:start + length])
        got = mine[g]
        if got is None:
            assert ref.area <= 1e-12, (g, ref.area)
            continue
        assert got.is_valid
        # areas and the Hausdorff distance, not an overlay: GEOS's own overlay of two copies of a triangle a few
        # ulps apart can be wrong (intersection 0, union twice the area: seen with GEOS 3.14)
        assert abs(got.area - ref.area) <= 1e-9 * max(ref.area, 1e-3), (g, got.wkt, ref.wkt)
        assert got.hausdorff_distance(ref) <= 1e-9, (g, got.wkt, ref.wkt)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), spread=st.sampled_from([0.02, 0.3, 1.5]))
def test_groups_of_shadows_match_the_overlay(seed: int, spread: float) -> None:
    """The chord tube's case: the shadow pentagons of nearby points behind one convex blocker (they share the
    tangent vertices, the hard case for clipping), in groups of one to eight, either orientation."""
    rng = np.random.default_rng(seed)
    ring = _convex(rng, int(rng.integers(3, 9)), bool(rng.integers(2)))
    blocker = shapely.Polygon(ring)
    sizes = rng.integers(1, 9, 12)
    points = np.repeat(rng.uniform(-4.0, 4.0, (12, 2)), sizes, axis=0) + rng.normal(0.0, spread, (sizes.sum(), 2))
    owner = np.repeat(np.arange(12), sizes)
    outside = np.asarray(shapely.distance(blocker, shapely.points(points)), dtype=float) > 1e-6
    points, owner = points[outside], owner[outside]
    if points.shape[0] == 0:
        return
    pentagons = _shadows(points, ring, 12.0)
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    lengths = np.diff(np.r_[starts, owner.size])
    _check(pentagons, starts, lengths)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_random_convex_polygons_match_the_overlay(seed: int) -> None:
    """Random convex hexagons of either orientation, overlapping, disjoint or nested, in groups of one to five."""
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 6, 10)
    polygons = np.stack([_convex(rng, 6, bool(rng.integers(2))) for _ in range(int(sizes.sum()))])
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    _check(polygons, starts, sizes)


def test_orientation_and_the_trivial_cases() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert orientation(np.stack([square, square[::-1]])).tolist() == [1.0, -1.0]
    far = square + 5.0
    out = intersect_convex_groups(np.stack([square, far, square, square[::-1] * 0.5 + 0.25]),
                                  np.array([0, 2]), np.array([2, 2]))
    assert out[0] is None  # disjoint
    assert abs(out[1].area - 0.25) < 1e-15  # nested: the inner square, whatever the orientations
    alone = intersect_convex_groups(square[None], np.array([0]), np.array([1]))
    assert abs(alone[0].area - 1.0) < 1e-15
    empty = intersect_convex_groups(np.empty((0, 4, 2)), np.empty(0, dtype=int), np.empty(0, dtype=int))
    assert empty.shape == (0,)
