"""The field's map catching up with the sensed map a budget at a time (rip_opt/reactive/map_staging.py).

References: the cache's own count of the work it did (``DiffeomorphismCache.work_done``: every polygon it
built or updated), a map built from nothing on the sensed polygons (``build_diffeomorphism``) for the map the
field ends on, and the distances of the polygons from the robot for the order they are mapped in.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from rip_opt.reactive.controller import ReactiveController
from rip_opt.reactive.diffeomorphism import build_diffeomorphism
from rip_opt.reactive.map_staging import MapStaging
from rip_opt.reactive.sensed import SensedWorld

SIZE = 12.0
#: 24 disjoint squares on a grid, away from the boundary.
SQUARES = tuple(box(1.0 + 1.6 * i, 1.0 + 1.8 * j, 1.6 + 1.6 * i, 1.6 + 1.8 * j) for i in range(6) for j in range(4))


def _sensed(indices: list[int]) -> SensedWorld:
    return SensedWorld(mapped_polygons=tuple(SQUARES[k] for k in indices))


@settings(max_examples=40, deadline=None)
@given(budget=st.integers(0, 3), maps=st.lists(st.sets(st.integers(0, len(SQUARES) - 1), max_size=12), min_size=1,
                                                max_size=4),
       x=st.floats(0.3, SIZE - 0.3), y=st.floats(0.3, SIZE - 0.3))
def test_no_period_does_more_map_work_than_its_budget_and_the_map_catches_up(budget: int, maps: list[set[int]],
                                                                              x: float, y: float) -> None:
    controller = ReactiveController(box(0.0, 0.0, SIZE, SIZE), 0.25, 0.5, 1.5, 3.0)
    staging = MapStaging(controller)
    point = np.array([x, y])
    body = controller.field_radius(None)
    first = _sensed([])
    controller.diffeomorphism(first, body, staging.polygons(first, None, None, point))  # standing: at once
    units = max(budget, 1)
    for chosen in maps:
        sensed = _sensed(sorted(chosen))
        outstanding = controller.map_work(sensed)
        periods = 0
        while True:
            done = controller.cache.work_done
            field = staging.polygons(sensed, None, budget, point)
            controller.diffeomorphism(sensed, body, field)
            assert controller.cache.work_done - done <= units  # the cache's own count
            periods += 1
            if controller.map_work(sensed, None, field) == 0 and set(shapely.to_wkb(list(field))) == set(
                    shapely.to_wkb(list(sensed.mapped_polygons))):
                break
            assert periods <= outstanding + 1, "the field's map does not catch up"
        assert periods <= math.ceil(outstanding / units) + 1
    # the map the field ends on is the map built from nothing on the sensed polygons
    last = _sensed(sorted(maps[-1]))
    staged = controller.diffeomorphism(last, body, staging.polygons(last, None, budget, point))
    fresh = build_diffeomorphism(controller.workspace, last.mapped_polygons, body, controller.params.diffeo)
    rng = np.random.default_rng(0)
    for q in rng.uniform(0.3, SIZE - 0.3, (60, 2)):
        np.testing.assert_allclose(staged.evaluate(q).h, fresh.evaluate(q).h, rtol=0, atol=1e-9)


def test_the_polygons_nearest_the_robot_are_mapped_first() -> None:
    controller = ReactiveController(box(0.0, 0.0, SIZE, SIZE), 0.25, 0.5, 1.5, 3.0)
    staging = MapStaging(controller)
    point = np.array([0.5, 0.5])
    body = controller.field_radius(None)
    empty = _sensed([])
    controller.diffeomorphism(empty, body, staging.polygons(empty, None, None, point))
    sensed = _sensed(list(range(len(SQUARES))))
    order = np.argsort([g.distance(shapely.Point(point)) for g in SQUARES], kind="stable")
    mapped: list[bytes] = []
    for _ in range(4):
        field = staging.polygons(sensed, None, 2, point)
        controller.diffeomorphism(sensed, body, field)
        mapped = shapely.to_wkb(list(field)).tolist()
    assert staging.lagging_periods == 4 and staging.spread_updates == 1 and staging.outstanding == len(SQUARES)
    assert set(mapped) == set(shapely.to_wkb([SQUARES[k] for k in order[:8]]).tolist())
