"""Fix mode's free-disk test of candidate spots (``rip_opt.agent.placement._disk_free``) against the exhaustive
reference: the robot free at the spot and the free space's exact clearance at least the threshold.

``_disk_free`` decides most points by GEOS's point–boundary distance and asks the exact clearance only within
``DECISION_SLACK`` of the threshold; the answers must be the reference's for every point, also for points put
at the threshold's distance from an obstacle (where the two distances could disagree by rounding).
"""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from rip_opt.agent.placement import _disk_free
from rip_opt.world.shapes import PolygonObstacle
from rip_opt.world.workspace import Workspace


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.1, 0.6))
def test_disk_free_answers_as_the_exact_clearance(seed: int, disk_radius: float) -> None:
    rng = np.random.default_rng(seed)
    obstacles = []
    for k in range(int(rng.integers(1, 6))):
        x, y = rng.uniform(1, 9, 2)
        w, h = rng.uniform(0.3, 1.5, 2)
        obstacles.append(PolygonObstacle(f"o{k}", tuple(box(x, y, x + w, y + h).exterior.coords)[:-1]))
    workspace = Workspace(((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)), tuple(obstacles))
    free = workspace.free_space(0.3, [])
    need = max(disk_radius - free.radius, 0.0) + 0.05
    candidates = rng.uniform(0, 10, (400, 2))
    # points at the threshold's distance from the free space's boundary, and a hair either side
    boundary = free.region.boundary
    on = np.asarray(shapely.get_coordinates(shapely.line_interpolate_point(boundary, rng.uniform(0, 1, 60),
                                                                          normalized=True)))
    inward = np.asarray(shapely.get_coordinates(shapely.offset_curve(boundary, -need))) if need > 0 else on
    near = inward[rng.integers(0, len(inward), 60)] + rng.choice([-1e-10, 0.0, 1e-10], (60, 2))
    candidates = np.vstack([candidates, on, near])
    reference = np.asarray(free.contains(candidates), dtype=bool)
    reference[reference] = free.clearance(candidates[reference]) >= need
    assert np.array_equal(_disk_free(free, candidates, disk_radius), reference)
