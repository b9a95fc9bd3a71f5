"""What the robot has learnt of the unknown obstacles from its range scans (docs/concepts/models.md#workspace).

The robot's perception recognises the obstacle each beam hits (:class:`~rip_opt.agent.messages.RecognisedObstacle`).
Familiar polygons join the map whole the moment any beam hits them.  Strongly convex obstacles are known
only through range readings: the planner's map holds the convex hull of every point the beams hit on them
(buffered by ``hull_margin``), which grows as the robot sees more of them.  The reactive controller uses the
map, the convex obstacles and the movable objects hit by the current scan (:class:`SensedWorld`).

No truth is read here: everything comes from observations (docs/concepts/agent-and-worlds.md#the-agent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from rip_opt.agent.messages import MessageError, Observation, ObstacleKind, RecognisedObstacle
from rip_opt.reactive.sensed import SensedWorld
from rip_opt.world.geometry import unique_rows
from rip_opt.world.shapes import CircleObstacle, Obstacle, PolygonObstacle
from rip_opt.world.workspace import Workspace


@dataclass(frozen=True, eq=False)
class _Parse:
    """What :meth:`SensedMap.observe` made of a recognition (the very object ``recognised``, with ``holding``),
    reused while a world sends the same recognition again: the convex obstacles' hits ``(id, name, index)``
    and geometries, the disks' arrays and shares, the scanned objects by name."""

    recognised: tuple[RecognisedObstacle, ...]
    holding: str | None
    convex_hits: tuple[tuple[int, str, int], ...]
    convex_geoms: tuple[BaseGeometry, ...]
    centers: np.ndarray
    radii: np.ndarray
    share: np.ndarray | None
    scanned_objects: dict[str, CircleObstacle]


class SensedMap:
    """The map the robot builds from its scans (owned by one agent)."""

    def __init__(self, workspace: Workspace, hull_margin: float = 0.05) -> None:
        self.hull_margin = hull_margin
        self._known_geoms = tuple(o.geometry for o in workspace.obstacles)
        self._familiar: dict[int, Obstacle] = {}  # recognised id -> shape, identified whole
        self._convex_names: dict[int, str] = {}
        self.convex_points: dict[int, list[np.ndarray]] = {}
        self._map_version = 0
        self._mapped_version = 0  # of the mapped polygons alone (convex hits change the map, not them)
        self._planning_cache: tuple[int, tuple[Obstacle, ...]] | None = None
        self._mapped_cache: tuple[int, tuple[BaseGeometry, ...]] | None = None
        # per convex obstacle: the vertices of the hull of its rounded hit points so far (as a set and in
        # the hull's order), how many chunks of convex_points they include, the sensed obstacle built last
        self._hull_core: dict[int, np.ndarray] = {}
        self._hull_ring: dict[int, np.ndarray] = {}
        self._hull_chunks: dict[int, int] = {}
        self._hull_obstacle: dict[int, PolygonObstacle] = {}
        self._scanned_objects: dict[str, CircleObstacle] = {}
        self._last_seen_objects: dict[str, CircleObstacle] = {}
        self._parsed: _Parse | None = None  # the last recognition taken in and what observe made of it

    @property
    def map_version(self) -> int:
        """Increases whenever the map (identified polygons, convex hulls) changes."""
        return self._map_version

    def observe(self, observation: Observation) -> SensedWorld:
        """Take in ``observation``'s scan; returns what the reactive controller may use now.

        Mapped polygons: the known ones, then the identified familiar ones by id; convex obstacles and
        movable disks: those the scan hits, by id.
        """
        scan = observation.scan
        recognised = observation.recognised
        parsed = self._parsed
        if parsed is not None and parsed.recognised is recognised and parsed.holding == observation.holding:
            # the world sent the very recognition of the last period (a world keeps it while the same obstacles
            # are hit): the same lists, arrays and checks; only the convex obstacles' new hits are taken in
            if scan is not None:
                for ident, name, k in parsed.convex_hits:
                    self._add_hits(ident, name, observation, k)
            self._scanned_objects = parsed.scanned_objects
            self._last_seen_objects.update(parsed.scanned_objects)
            return SensedWorld.from_checked_parts(self.mapped_polygons(), parsed.convex_geoms, parsed.centers,
                                                  parsed.radii, None, parsed.share)
        convex_hits: list[tuple[int, str, int]] = []
        convex: list[tuple[int, BaseGeometry]] = []
        movable: list[tuple[int, CircleObstacle]] = []
        scanned_objects: dict[str, CircleObstacle] = {}
        robots: set[int] = set()
        for k, seen in enumerate(recognised):
            kind = seen.kind
            if seen.shape is None or (kind is ObstacleKind.MOVABLE and seen.name == observation.holding):
                continue  # the outline (part of the map) or the object in the gripper
            if kind is ObstacleKind.FAMILIAR:
                if seen.id not in self._familiar:
                    self._familiar[seen.id] = seen.shape
                    self._map_version += 1
                    self._mapped_version += 1
            elif kind is ObstacleKind.CONVEX:
                convex.append((seen.id, seen.shape.geometry))
                convex_hits.append((seen.id, seen.name, k))
                if scan is not None:
                    self._add_hits(seen.id, seen.name, observation, k)
            elif kind in (ObstacleKind.MOVABLE, ObstacleKind.ROBOT) and isinstance(seen.shape, CircleObstacle):
                movable.append((seen.id, seen.shape))
                if kind is ObstacleKind.MOVABLE:
                    scanned_objects[seen.name] = seen.shape
                if kind is ObstacleKind.ROBOT:
                    robots.add(seen.id)
        convex.sort(key=lambda item: item[0])
        movable.sort(key=lambda item: item[0])
        centers = np.array([m.center for _, m in movable], dtype=float).reshape(-1, 2)
        radii = np.array([m.radius for _, m in movable], dtype=float)
        share = None
        if robots:  # teammates filter too: each of a pair takes half the barrier (docs/concepts/teams.md)
            share = np.array([0.5 if ident in robots else 1.0 for ident, _ in movable])
        # CircleObstacle checked each already; on plain floats (a few disks: numpy's per-call cost would dominate)
        if not all(math.isfinite(m.center[0]) and math.isfinite(m.center[1]) and m.radius > 0 for _, m in movable):
            raise MessageError("a recognised disk has a non-finite centre or a non-positive radius")
        self._scanned_objects = scanned_objects
        self._last_seen_objects.update(scanned_objects)
        for array in (centers, radii, share):
            if array is not None:
                array.setflags(write=False)  # kept for the next periods' worlds: nobody may change them
        convex_geoms = tuple(g for _, g in convex)
        self._parsed = _Parse(recognised, observation.holding, tuple(convex_hits), convex_geoms, centers, radii, share,
                              scanned_objects)
        # the shapes are the world's obstacle types (polygonal, non-empty) and the disks are checked above
        return SensedWorld.from_checked_parts(self.mapped_polygons(), convex_geoms, centers, radii, None, share)

    def _add_hits(self, ident: int, name: str, observation: Observation, index: int) -> None:
        scan = observation.scan
        assert scan is not None
        mask = scan.hit == index
        if not mask.any():
            return
        hits = scan.end_points(observation.pose[:2], mask)
        self._convex_names[ident] = name
        self.convex_points.setdefault(ident, []).append(hits)
        self._map_version += 1

    def scanned_objects(self) -> dict[str, CircleObstacle]:
        """The movable objects the last scan recognised, by name, with the disks it saw (range sensing sees
        an object wherever it is, also where the camera's belief does not expect it)."""
        return dict(self._scanned_objects)

    def last_seen_object(self, name: str) -> CircleObstacle | None:
        """The disk of movable object ``name`` as the last scan that recognised it saw it, or None."""
        return self._last_seen_objects.get(name)

    def forget_object(self, name: str) -> None:
        """Drop what the scans saw of ``name`` (it was grasped: where it lay is no longer where it is)."""
        self._last_seen_objects.pop(name, None)

    def mapped_polygons(self) -> tuple[BaseGeometry, ...]:
        """The known polygons, then the identified familiar ones (by id): what the diffeomorphism maps."""
        if self._mapped_cache is None or self._mapped_cache[0] != self._mapped_version:
            geoms = (*self._known_geoms, *(self._familiar[k].geometry for k in sorted(self._familiar)))
            self._mapped_cache = (self._mapped_version, geoms)
        return self._mapped_cache[1]

    def identified_names(self) -> tuple[str, ...]:
        names = [self._familiar[k].name for k in sorted(self._familiar)]
        names += [self._convex_names[k] for k in sorted(self.convex_points)]
        return tuple(names)

    def planning_obstacles(self) -> tuple[Obstacle, ...]:
        """Sensed obstacles for the planners: identified familiar polygons and hulls of convex hits."""
        if self._planning_cache is not None and self._planning_cache[0] == self._map_version:
            return self._planning_cache[1]
        out: list[Obstacle] = [self._familiar[k] for k in sorted(self._familiar)]
        for k in sorted(self.convex_points):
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
        seen = self._hull_chunks.get(k, 0)
        cached = self._hull_obstacle.get(k)
        if cached is not None and seen == len(chunks):
            return cached
        fresh = np.round(np.vstack(chunks[seen:]), 4)
        pts = unique_rows(np.vstack([self._hull_core.get(k, np.empty((0, 2))), fresh]))
        hull = shapely.convex_hull(shapely.multipoints(pts))
        ring = shapely.get_coordinates(hull)
        self._hull_chunks[k] = len(chunks)
        if cached is not None and np.array_equal(ring, self._hull_ring[k]):
            return cached  # the same hull, vertex for vertex: the same buffer
        self._hull_ring[k] = ring
        self._hull_core[k] = unique_rows(ring)
        shape = shapely.simplify(hull.buffer(self.hull_margin, quad_segs=4), 0.005)
        coords = np.asarray(shape.exterior.coords)[:-1]
        obstacle = PolygonObstacle(self._convex_names[k], tuple(map(tuple, coords)), familiar=False)
        self._hull_obstacle[k] = obstacle
        return obstacle

    def shapes(self) -> tuple[tuple[str, np.ndarray], ...]:
        """Names and vertex arrays of the sensed obstacles (for the trace)."""
        return tuple((o.name, np.asarray(o.vertices)) for o in self.planning_obstacles()
                     if isinstance(o, PolygonObstacle))
