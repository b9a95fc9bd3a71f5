"""pyrobosim worlds as scenarios (optional extra ``pip install rip_opt[pyrobosim]``; DESIGN §9).

:func:`load_pyrobosim_world` reads a pyrobosim world YAML file with pyrobosim's own loader
(``pyrobosim.core.WorldYamlLoader``) and maps it onto a :class:`~rip_opt.world.scenario.Scenario`.
The reading, entity by entity:

* **Workspace Ω.**  In pyrobosim a room's or hallway's ``polygon`` is its floor; its walls are the
  band of width ``wall_width`` around it (``buffered_polygon − polygon``).  (Its
  ``internal_collision_polygon`` is that floor shrunk by pyrobosim's inflation radius and minus the
  furniture: pyrobosim's own configuration space, not the geometry.)  Ω is the exterior ring of the
  union ``U`` of the floors; when ``U`` falls apart (a hallway missing), the part
  holding the robot is kept and everything outside it is left out (logged).  Each interior ring of
  ``U`` (an island of walls between rooms and hallways) becomes a known polygonal obstacle
  ``wall_<k>``: our workspace fills holes of obstacles, and an interior ring is hole-free by nature.
  Walls are the map: they are known, not sensed.
* **Locations** (furniture).  Their footprint (``location.polygon``) is a known obstacle
  ``<location>_footprint``: the robot cannot enter it.  The location is also a region named after it:
  the square of side ``region_size`` centred at the location's first navigation pose (that of its
  first object spawn when the location has none: where pyrobosim's robot stands to use it), cut to
  ``Ω`` minus the walls, the furniture and the regions of the locations listed before it (regions
  must not overlap: one put-down is one release letter), kept as the piece holding the navigation pose.
  ``release(o, table0)`` therefore means "put ``o`` down in front of table0".
* **Objects.**  pyrobosim's objects stand on a location (inside its footprint), where our disk-shaped
  movable objects cannot be (they must lie in free space).  Each object is placed on the floor next to
  its location instead: on the ring ``∂(footprint ⊕ B(ρ + gap))``, at the point of that ring nearest
  to pyrobosim's position that is free for the object, keeps ``gap`` from the objects placed before
  it, leaves a free spot on its grasp circle of radius ``r + ρ`` for the robot and, where such a point
  exists, keeps ``ρ + gap`` off every location's region (the regions stay free for put-downs).  ``ρ`` is the
  radius of the circle circumscribing the object's footprint (at least ``min_object_radius``).  The
  prior is ``N(p, prior_std² I)`` centred at the placed position ``p`` (the world file is the robot's
  belief; its spread ``prior_std`` is the parameter that says how much to trust it).  Names are
  pyrobosim's (``banana0``, ``gala`` …).
* **Robot.**  The world's first robot (or ``robot_name``): its pose, its radius, its velocity
  limits (``v_max``, ``omega_max`` when the world gives none or infinite ones); the camera range is
  ``sensing_range``.  The mission step ``dt`` is lowered to the bound ``0.25 r / v_max``.
* **Unknown obstacles:** none (a pyrobosim world has no truth beyond its map); add them to the
  scenario with :func:`dataclasses.replace` to test sensing.

pyrobosim samples poses for objects given without one; the loader seeds numpy's and Python's global
generators with ``seed`` for the duration of the load and restores them after it, so a world file
and a seed give one scenario.
"""

from __future__ import annotations

import contextlib
import logging
import math
import random
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import ScenarioError
from rip_opt.params.mission import DT_FRACTION
from rip_opt.world.scenario import Scenario, parse_scenario

logger = logging.getLogger(__name__)

#: Simplification tolerance of the polygons read from pyrobosim (m).
SIMPLIFY = 0.005


@dataclass(frozen=True)
class PyrobosimOptions:
    """How a pyrobosim world is read (module docstring).

    Parameters
    ----------
    task : str
        The LTL task over the world's object and location names.
    prior_std : float
        Standard deviation of each object's prior (m).
    sensing_range : float
        Camera and range-sensor range (m).
    region_size : float or None
        Side of each location's region (m); default ``max(0.6, 4 (r + ρ_max))``.
    gap : float
        Gap between a placed object and its furniture or another object (m).
    min_object_radius : float
        Smallest object radius (m).
    v_max, omega_max : float
        Velocity limits used when the world gives none (or infinite ones).
    robot_name : str or None
        The robot to use; default the first.
    seed : int
        Seed of pyrobosim's sampling during the load.
    """

    task: str = "true"
    prior_std: float = 0.2
    sensing_range: float = 2.5
    region_size: float | None = None
    gap: float = 0.03
    min_object_radius: float = 0.05
    v_max: float = 0.5
    omega_max: float = 1.5
    robot_name: str | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("prior_std", "sensing_range", "min_object_radius", "v_max", "omega_max"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ScenarioError(f"pyrobosim option {name} must be a positive number, got {value!r}")
        if not (math.isfinite(self.gap) and self.gap >= 0):
            raise ScenarioError(f"pyrobosim option gap must be non-negative, got {self.gap!r}")
        if self.region_size is not None and not (math.isfinite(self.region_size) and self.region_size > 0):
            raise ScenarioError(f"pyrobosim option region_size must be positive, got {self.region_size!r}")


@contextlib.contextmanager
def _seeded(seed: int) -> Iterator[None]:
    np_state = np.random.get_state()
    py_state = random.getstate()
    np.random.seed(seed)
    random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(np_state)
        random.setstate(py_state)


def _ring(coords: Any) -> list[list[float]]:
    pts = [[float(x), float(y)] for x, y in list(coords)[:-1]]
    return pts


def _simple(geom: BaseGeometry) -> Polygon:
    """The largest polygon of ``geom`` without holes, simplified."""
    if geom.geom_type == "MultiPolygon" or geom.geom_type == "GeometryCollection":
        parts = [g for g in getattr(geom, "geoms", []) if g.geom_type == "Polygon"]
        geom = max(parts, key=lambda g: g.area)
    poly = Polygon(geom.exterior).simplify(SIMPLIFY, preserve_topology=True)
    return poly if poly.is_valid else poly.convex_hull


def _read_world(path: Path, seed: int) -> Any:
    try:
        from pyrobosim.core import WorldYamlLoader
    except ImportError as exc:  # pragma: no cover - depends on the installed extras
        raise ScenarioError("pyrobosim worlds need the optional extra: pip install 'rip_opt[pyrobosim]'") from exc
    if not path.is_file():
        raise ScenarioError(f"pyrobosim world file {str(path)!r} does not exist")
    previous = logging.root.manager.disable
    with _seeded(seed):
        try:
            logging.disable(logging.INFO)  # pyrobosim logs every entity it creates
            return WorldYamlLoader().from_file(str(path))
        except Exception as exc:  # pyrobosim raises plain exceptions of many kinds for bad files
            raise ScenarioError(f"pyrobosim could not load {str(path)!r}: {type(exc).__name__}: {exc}") from exc
        finally:
            logging.disable(previous)


def load_pyrobosim_world(path: str | Path, options: PyrobosimOptions | None = None,
                         tables: Mapping[str, Any] | None = None) -> Scenario:
    """Read the pyrobosim world YAML ``path`` into a validated :class:`Scenario` (module docstring).

    Parameters
    ----------
    path : str or Path
        The world file.
    options : PyrobosimOptions, optional
        Task and reading parameters.
    tables : mapping, optional
        Parameter tables of the scenario (``planner``, ``refine``, ``controller``, ``mission``).

    Returns
    -------
    Scenario
        Named after the world (``params.name``).

    Raises
    ------
    ScenarioError
        When pyrobosim is not installed, the file is missing or pyrobosim rejects it, the world has no
        room or no robot, the robot stands outside every room and hallway, an object finds no free spot
        next to its location, or the scenario built is invalid (e.g. a task naming an unknown object).
    """
    opts = options or PyrobosimOptions()
    world = _read_world(Path(path), opts.seed)
    if not world.rooms:
        raise ScenarioError(f"pyrobosim world {str(path)!r} has no rooms")
    if not world.robots:
        raise ScenarioError(f"pyrobosim world {str(path)!r} has no robot")
    robots = {r.name: r for r in world.robots}
    if opts.robot_name is not None and opts.robot_name not in robots:
        raise ScenarioError(f"pyrobosim world has no robot {opts.robot_name!r}; robots: {sorted(robots)}")
    robot = robots[opts.robot_name] if opts.robot_name is not None else world.robots[0]
    pose = robot.get_pose()
    start = (float(pose.x), float(pose.y), float(pose.get_yaw()))
    radius = float(robot.radius)

    interiors = [r.polygon for r in world.rooms] + [h.polygon for h in world.hallways]
    union = shapely.union_all(interiors)
    parts = list(getattr(union, "geoms", [union]))
    here = [p for p in parts if p.covers(Point(start[:2]))]
    if not here:
        raise ScenarioError(f"the robot {robot.name!r} at ({start[0]:.2f}, {start[1]:.2f}) stands in no room or "
                            f"hallway of {str(path)!r}")
    area = here[0]
    if len(parts) > 1:
        logger.warning("%s: the rooms and hallways fall into %d parts; only the robot's (%.1f of %.1f m²) is kept",
                       path, len(parts), area.area, union.area)
    outline = Polygon(area.exterior).simplify(SIMPLIFY, preserve_topology=True)
    obstacles: list[dict[str, Any]] = []
    for k, hole in enumerate(area.interiors):
        island = Polygon(hole).simplify(SIMPLIFY, preserve_topology=True)
        if island.area > 1e-6:
            obstacles.append({"name": f"wall_{k}", "vertices": _ring(island.exterior.coords)})
    furniture: list[tuple[str, Polygon, Any]] = []
    for loc in world.locations:
        foot = _simple(loc.polygon)
        if not foot.intersects(outline):
            logger.warning("%s: location %s lies outside the robot's rooms; left out", path, loc.name)
            continue
        furniture.append((loc.name, foot, loc))
        obstacles.append({"name": f"{loc.name}_footprint", "vertices": _ring(foot.exterior.coords)})
    blocked = shapely.union_all([Polygon(o["vertices"]) for o in obstacles]) if obstacles else Polygon()
    floor = outline.difference(blocked)

    by_location = {name: (foot, loc) for name, foot, loc in furniture}
    kept = []
    for obj in world.objects:
        location = obj.parent.parent if getattr(obj.parent, "parent", None) is not None else obj.parent
        if location.name not in by_location:
            logger.warning("%s: object %s is on %s, which is left out; the object is left out too",
                           path, obj.name, location.name)
            continue
        rho = max(opts.min_object_radius, float(shapely.minimum_bounding_radius(obj.raw_polygon)))
        kept.append((obj, location.name, rho))
    rho_max = max([rho for _, _, rho in kept], default=opts.min_object_radius)
    size = opts.region_size if opts.region_size is not None else max(0.6, 4.0 * (radius + rho_max))
    regions: list[dict[str, Any]] = []
    for name, _foot, loc in furniture:
        navs = list(loc.nav_poses or []) + [n for spawn in getattr(loc, "children", []) for n in spawn.nav_poses or []]
        if not navs:
            logger.warning("%s: location %s has no navigation pose; it gets no region", path, name)
            continue
        nav = navs[0]
        centre = Point(float(nav.x), float(nav.y))
        cut = floor.intersection(box(centre.x - size / 2, centre.y - size / 2, centre.x + size / 2,
                                     centre.y + size / 2))
        for taken in regions:  # regions must not overlap (one release letter per put-down)
            cut = cut.difference(Polygon(taken["vertices"]))
        pieces = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "Polygon" and g.covers(centre)]
        if not pieces:
            continue
        piece = Polygon(pieces[0].exterior).simplify(SIMPLIFY, preserve_topology=True)
        regions.append({"name": name, "vertices": _ring(piece.exterior.coords)})
    # Regions are where the robot stands and puts objects down: objects go beside them when they can.
    keep_clear = shapely.union_all([Polygon(r["vertices"]) for r in regions]) if regions else Polygon()

    objects: list[dict[str, Any]] = []
    placed: list[tuple[np.ndarray, float]] = []
    for obj, location_name, rho in kept:
        foot, _ = by_location[location_name]
        near = np.array([obj.pose.x, obj.pose.y])
        spot = _place(floor, foot, near, rho, radius, opts.gap, placed, keep_clear.buffer(rho + opts.gap))
        if spot is None:
            spot = _place(floor, foot, near, rho, radius, opts.gap, placed, Polygon())
        if spot is None:
            raise ScenarioError(f"object {obj.name!r} finds no free spot on the floor next to {location_name!r}")
        placed.append((spot, rho))
        var = opts.prior_std ** 2
        objects.append({"name": obj.name, "radius": rho, "position": spot.tolist(), "prior_mean": spot.tolist(),
                        "prior_cov": [[var, 0.0], [0.0, var]]})

    v_max, omega_max = (float(v) for v in np.asarray(robot.dynamics.vel_limits, dtype=float)[[0, 2]])
    v_max = v_max if math.isfinite(v_max) and v_max > 0 else opts.v_max
    omega_max = omega_max if math.isfinite(omega_max) and omega_max > 0 else opts.omega_max
    data: dict[str, Any] = {
        "name": str(world.name),
        "description": f"pyrobosim world {Path(path).name}: {len(world.rooms)} rooms, {len(world.hallways)} hallways.",
        "workspace": {"boundary": _ring(outline.exterior.coords), "obstacles": obstacles},
        "regions": regions,
        "objects": objects,
        "robot": {"start": list(start), "radius": radius, "v_max": v_max, "omega_max": omega_max,
                  "sensing_range": opts.sensing_range},
        "task": {"ltl": opts.task},
    }
    extra = dict(tables or {})
    mission = dict(extra.pop("mission", {}))
    bound = DT_FRACTION * radius / v_max
    mission.setdefault("dt", min(0.05, math.floor(bound * 1000) / 1000))
    data["mission"] = mission
    data.update(extra)
    return parse_scenario(data, default_name=str(world.name))


def _place(floor: BaseGeometry, foot: Polygon, near: np.ndarray, rho: float, robot_radius: float, gap: float,
           placed: list[tuple[np.ndarray, float]], avoid: BaseGeometry, spacing: float = 0.01) -> np.ndarray | None:
    """The point of ``∂(foot ⊕ B(ρ + gap))`` nearest ``near`` where the object fits (module docstring)."""
    ring = foot.buffer(rho + gap, quad_segs=16).exterior
    n = max(16, int(ring.length / spacing))
    fractions = np.linspace(0, 1, n, endpoint=False)
    candidates = np.array([ring.interpolate(t, normalized=True).coords[0] for t in fractions])
    order = np.argsort(np.linalg.norm(candidates - near, axis=1))
    object_free = floor.buffer(-rho * 1.001, quad_segs=16)
    robot_free = floor.buffer(-robot_radius * 1.001, quad_segs=16)
    shapely.prepare(object_free)
    shapely.prepare(robot_free)
    angles = np.linspace(0, 2 * math.pi, 72, endpoint=False)
    for c in candidates[order]:
        if not object_free.contains(Point(c)) or avoid.intersects(Point(c)):
            continue
        if any(np.linalg.norm(c - p) < rho + r + gap for p, r in placed):
            continue
        grasp = c + (robot_radius + rho + 0.02) * np.column_stack([np.cos(angles), np.sin(angles)])
        free = shapely.contains_xy(robot_free, grasp[:, 0], grasp[:, 1])
        others = [np.linalg.norm(grasp - p, axis=1) >= robot_radius + r for p, r in placed]
        if others:
            free &= np.logical_and.reduce(others)
        if free.any():
            return np.asarray(c, dtype=float)
    return None

