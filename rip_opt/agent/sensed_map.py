"""What the robot has learnt of the unknown obstacles, from its range sensor (DESIGN §3, §7).

The true static world (known, familiar and convex obstacles) is stacked into one range sensor once per
run; movable objects are scanned as exact disks.  Familiar polygons are identified and localised whole
the moment any ray hits them.  Strongly convex
obstacles are known only through range readings: the planner's map holds the convex hull of every
point the rays hit on them (buffered by ``hull_margin``), which grows as the robot sees more of them.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPoint

from rip_opt.reactive.range_sensor import RangeSensor
from rip_opt.reactive.sensed import SensedWorld, sense
from rip_opt.world.scenario import Scenario
from rip_opt.world.shapes import Obstacle, PolygonObstacle


class SensorMemory:
    """Range sensing of the true world plus the memory of what was seen (owned by one mission run)."""

    def __init__(self, scenario: Scenario, n_rays: int, max_range: float, hull_margin: float = 0.05) -> None:
        self.scenario = scenario
        self.n_rays = n_rays
        self.max_range = max_range
        self.hull_margin = hull_margin
        self.known = [o.geometry for o in scenario.workspace.obstacles]
        self.familiar = [o for o in scenario.unknown_obstacles if o.familiar]
        self.convex = [o for o in scenario.unknown_obstacles if not o.familiar]
        self._known_geoms = list(self.known)
        self._familiar_geoms = [o.geometry for o in self.familiar]
        self._convex_geoms = [o.geometry for o in self.convex]
        # The true static world never changes: its edges are stacked once for every scan.
        self._sensor = RangeSensor([*self._known_geoms, *self._familiar_geoms, *self._convex_geoms])
        self.identified: set[int] = set()
        self.convex_points: list[list[np.ndarray]] = [[] for _ in self.convex]
        self._map_version = 0
        self._planning_cache: tuple[int, tuple[Obstacle, ...]] | None = None
        # per convex obstacle: the vertices of the hull of its rounded hit points so far (as a set and in
        # the hull's order), how many chunks of convex_points they include, the sensed obstacle built last
        self._hull_core: list[np.ndarray] = [np.empty((0, 2)) for _ in self.convex]
        self._hull_ring: list[np.ndarray] = [np.empty((0, 2)) for _ in self.convex]
        self._hull_chunks: list[int] = [0 for _ in self.convex]
        self._hull_obstacle: list[PolygonObstacle | None] = [None for _ in self.convex]

    @property
    def map_version(self) -> int:
        """Increases whenever the map (identified polygons, convex hulls) changes."""
        return self._map_version

    def observe(self, pose: np.ndarray, movable_centers: np.ndarray, movable_radii: np.ndarray) -> SensedWorld:
        """One scan from ``pose``; updates the memory and returns what the controller may use now."""
        result = sense(
            pose,
            self._known_geoms,
            self._familiar_geoms,
            self._convex_geoms,
            movable_centers,
            movable_radii,
            self.n_rays,
            self.max_range,
            already_identified=sorted(self.identified),
            sensor=self._sensor,
        )
        if set(result.identified) != self.identified:
            self.identified = set(result.identified)
            self._map_version += 1
        scan = result.world.scan
        seen = result.world.convex_obstacles  # the convex obstacles some ray hit, in order
        if scan is not None and seen:
            offset = len(self.known) + len(self.familiar)
            for k, geometry in enumerate(self._convex_geoms):
                if not any(g is geometry for g in seen):
                    continue  # no ray hit it: no points to add
                hits = scan.points[scan.hit_index == offset + k]
                if hits.size:
                    self.convex_points[k].append(hits)
                    self._map_version += 1
        return result.world

    def identified_names(self) -> tuple[str, ...]:
        names = [self.familiar[k].name for k in sorted(self.identified)]
        names += [self.convex[k].name for k in range(len(self.convex)) if self.convex_points[k]]
        return tuple(names)

    def planning_obstacles(self) -> tuple[Obstacle, ...]:
        """Sensed obstacles for the planners: identified familiar polygons and hulls of convex hits."""
        if self._planning_cache is not None and self._planning_cache[0] == self._map_version:
            return self._planning_cache[1]
        out: list[Obstacle] = [self.familiar[k] for k in sorted(self.identified)]
        for k, chunks in enumerate(self.convex_points):
            if chunks:
                out.append(self._convex_obstacle(k))
        result = tuple(out)
        self._planning_cache = (self._map_version, result)
        return result

    def _convex_obstacle(self, k: int) -> PolygonObstacle:
        """The sensed obstacle of convex obstacle ``k``: the convex hull of its hit points (rounded to
        0.1 mm, duplicates dropped), buffered by ``hull_margin`` and simplified.

        A point that is not a vertex of the hull of a set is not one of any larger set either, so the
        hull of (earlier hull vertices ∪ new points) is the hull of all points: only the vertices are
        kept between calls, and the buffer is rebuilt only when they change.
        """
        chunks = self.convex_points[k]
        seen = self._hull_chunks[k]
        cached = self._hull_obstacle[k]
        if cached is not None and seen == len(chunks):
            return cached
        fresh = np.round(np.vstack(chunks[seen:]), 4)
        pts = np.unique(np.vstack([self._hull_core[k], fresh]), axis=0)
        hull = MultiPoint(pts).convex_hull
        ring = shapely.get_coordinates(hull)
        self._hull_chunks[k] = len(chunks)
        if cached is not None and np.array_equal(ring, self._hull_ring[k]):
            return cached  # the same hull, vertex for vertex: the same buffer
        self._hull_ring[k] = ring
        self._hull_core[k] = np.unique(ring, axis=0)
        shape = shapely.simplify(hull.buffer(self.hull_margin, quad_segs=4), 0.005)
        coords = np.asarray(shape.exterior.coords)[:-1]
        obstacle = PolygonObstacle(self.convex[k].name, tuple(map(tuple, coords)), familiar=False)
        self._hull_obstacle[k] = obstacle
        return obstacle


def sensed_shapes(memory: SensorMemory) -> tuple[tuple[str, np.ndarray], ...]:
    """Names and vertex arrays of the sensed obstacles (for the trace)."""
    return tuple((o.name, np.asarray(o.vertices)) for o in memory.planning_obstacles()
                 if isinstance(o, PolygonObstacle))

