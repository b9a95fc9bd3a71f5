"""Shadow polygons against sampled line of sight (the lower bound and the refinement cells rely on both inclusions)."""

from __future__ import annotations

import numpy as np
import shapely
import shapely.ops

from rip_opt.informative.visibility import shadow_region


def _obstacles(rng: np.random.Generator, convex: bool) -> list:
    out = []
    for _ in range(3):
        c = rng.uniform(1, 9, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, 6))
        pts = c + np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(0.2, 1.0, (6, 1))
        out.append(shapely.MultiPoint(pts).convex_hull if convex else shapely.Polygon(pts).buffer(0))
    return out


def test_shadow_is_exactly_the_hidden_set_within_reach() -> None:
    """Every sampled point inside the shadow is hidden from the mean (the segment meets an obstacle), and every
    hidden point within ``reach · cos 30°`` is inside it — also for edges passing close to the mean."""
    rng = np.random.default_rng(5)
    reach = 6.0
    tested = 0
    for t in range(200):
        obstacles = _obstacles(rng, convex=t % 2 == 1)
        mu = rng.uniform(0, 10, 2)
        if t % 5 == 0:  # a mean right next to an edge: the edge subtends almost 180°
            near = shapely.ops.nearest_points(obstacles[0].exterior, shapely.Point(*mu))[0]
            mu = np.array([near.x, near.y]) + 0.02 * (mu - np.array([near.x, near.y])) / max(
                1e-9, float(np.hypot(*(mu - np.array([near.x, near.y])))))
        if any(o.covers(shapely.Point(*mu)) for o in obstacles):
            continue
        shadow = shadow_region(mu, obstacles, reach)
        pts = mu + rng.uniform(-8, 8, (500, 2))
        segs = shapely.linestrings(np.stack([np.broadcast_to(mu, pts.shape), pts], axis=1))
        hidden = np.zeros(pts.shape[0], dtype=bool)
        for o in obstacles:
            hidden |= shapely.intersects(o, segs)
        inside = shapely.intersects_xy(shadow, pts[:, 0], pts[:, 1])
        close = np.hypot(*(pts - mu).T) <= reach * np.cos(np.pi / 6)
        assert not np.any(inside & ~hidden), t
        assert not np.any(hidden & close & ~inside), t
        tested += 1
    assert tested > 150
