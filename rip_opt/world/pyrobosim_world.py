"""pyrobosim worlds as scenarios (extra ``pip install rip_opt[pyrobosim]``; docs/concepts/missions.md#scenarios).

:func:`import_pyrobosim_world` reads a pyrobosim world YAML file with pyrobosim's own loader
(``pyrobosim.core.WorldYamlLoader``), shuts the loaded world's robot and sensor threads down at once
(the process must be able to exit), and maps the world onto a
:class:`~rip_opt.world.scenario.Scenario`; :func:`load_pyrobosim_world` returns only the scenario.
The reading, entity by entity:

* **Workspace Ω.**  In pyrobosim a room's or hallway's ``polygon`` is its floor; its walls are the
  band of width ``wall_width`` around it.  The free floor is pyrobosim's own sensing polygon: the union
  ``U`` of the floors minus the ``closed_polygon`` of every closed hallway (``is_open: false``; closed =
  obstacle).  When ``U`` falls apart (a hallway closed or missing), the part holding the robot is kept
  and everything outside it is left out (named in a warning; a task that needs it says so).  Ω is the
  exterior ring of that part; each interior ring (an island of walls) becomes a known polygonal
  obstacle ``wall_<k>``.  Walls are the map: they are known, not sensed.
* **Furniture and other robots.**  Every location's footprint is a known obstacle
  ``<location>_footprint``; every robot but the one used is a known obstacle ``<robot>_robot`` (its
  disk at its pose).
* **Controller scale.**  The reactive field's margins scale with a small robot:
  ``field_margin = min(0.1, r/2)``, ``lookahead = min(0.05, r/4)``, ``margin = min(0.02, r/4)`` (the
  defaults for ``r ≥ 0.2``; ``field_margin ≥ lookahead + max(margin, lookahead)`` holds), and
  ``carry_barriers = true`` (robot and carried object each keep their own barrier, so the pair passes a
  hallway it physically fits through instead of the disk circumscribing both), unless the
  ``controller`` table sets them.  The planning disk is then ``R = r + field_margin``
  (``Scenario.planning_radius``); a hallway narrower than ``2R`` is named in a warning with the
  shortfall.
* **Regions.**  Every open location is a region named after it: its footprint and the squares of side
  ``region_size`` centred at *all* its navigation poses (the location's and its spawns'; the footprint
  grown by ``region_size / 2`` when it has none), cut to the floor (its own footprint kept inside,
  walls, other furniture and robots out), minus the regions made before it (regions must not overlap:
  one put-down is one release letter); the piece joined to the footprint, holes filled.  A location
  whose piece holds no object is merged into the region that covers its navigation pose
  (``release(o, trash)`` reads as ``release(o, table0)``, in a warning).  A closed location gets no
  region (warning).  Every room gets a region named after it from the squares at its navigation poses,
  where the location regions leave room.
* **Objects.**  pyrobosim's objects stand on a location, where our disks cannot be; each is placed on
  the floor next to its location by *one placement rule* (:class:`_Placer`): on the rings
  ``∂(footprint ⊕ B(ρ + g))``, ``g = gap, gap + 0.02, …``, the point nearest to pyrobosim's position
  where (a) the object's disk keeps ``gap`` from obstacles and other objects; (b) *the planner's grasp
  check* holds: some point of the circle ``∂B(p, R + ρ)`` is free for the planning disk ``R`` with the
  other objects as obstacles (the check of :class:`rip_opt.informative.grasp.GraspCircle`); (c) *the
  grasp and the first turn are collision-free*: from every direction ``u`` that passes (b), the robot
  standing at ``p + (r + ρ) u`` and turning with the object in its gripper sweeps the disk
  ``B(p + (r + ρ)u, r + 2ρ + turn_margin)``, which must be free of obstacles and other objects; (d)
  placing it keeps (b) for the objects placed before it and stays out of their swept disks; and, where
  such a point exists, keeps off the robot's start, the locations' regions (they stay free for
  put-downs) and the open hallways grown by ``2R + ρ_max`` (their mouths stay free for the robot and
  what it carries).  ``ρ`` is the
  radius of the circle circumscribing the object's footprint (at least ``min_object_radius``).  The
  prior is ``N(p, prior_std² I)``.  An object inside a closed location, or in a part of the world the
  robot cannot reach, is left out (warning).
* **Robot.**  The world's first robot (or ``robot_name``): its pose, radius and velocity limits; the
  camera range is ``sensing_range``.  The mission step ``dt`` is lowered to ``0.25 r / v_max``.

**Tasks in pyrobosim's vocabulary** (:func:`rewrite_task`, applied at load time and reported in
:attr:`PyrobosimImport.rewrites`): a room stands for every region in it
(``release(apple0, kitchen)`` → ``(release(apple0, kitchen) | release(apple0, table0) | …)``); an
object category for every object of it (``grasp(apple)`` → ``(grasp(apple0) | grasp(gala))``); a
spawn (``counter0_left``) for its location; a merged location for the region it joined.  Names the
import left out are errors that say why.

**Back to pyrobosim:** :func:`write_pyrobosim_world` writes a run's final state (robot pose; each
released object on the location of its region) as a world YAML that pyrobosim's loader reads.

pyrobosim samples poses for objects given without one; the loader seeds numpy's and Python's global
generators with ``seed`` for the duration of the load and restores them after it, so a world file
and a seed give one scenario.
"""

from __future__ import annotations

import contextlib
import logging
import math
import random
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import ScenarioError
from rip_opt.params.mission import DT_FRACTION
from rip_opt.world.scenario import Scenario, parse_scenario
from rip_opt.world.workspace import FreeSpace

logger = logging.getLogger(__name__)

#: Simplification tolerance of the polygons read from pyrobosim (m).
SIMPLIFY = 0.005
#: Directions sampled on a grasp circle by the placement rule (the planner samples 720; 72 every 5°).
PLACEMENT_DIRECTIONS = 72
#: Step between the rings of candidate spots around a footprint, and along each ring (m).
PLACEMENT_STEP = 0.02
#: Number of rings tried around a footprint.
PLACEMENT_RINGS = 40
#: A spot is taken at once when the turn is clean from this fraction of its grasp directions.
CLEAN_FRACTION = 1.0


@dataclass(frozen=True)
class PyrobosimOptions:
    """How a pyrobosim world is read (module docstring).

    Parameters
    ----------
    task : str
        The LTL task over the world's names (objects, categories, locations, spawns, rooms).
    prior_std : float
        Standard deviation of each object's prior (m).
    sensing_range : float
        Camera and range-sensor range (m).
    region_size : float or None
        Side of the squares of each location's and room's region (m); default ``max(0.6, 4 (r + ρ_max))``.
    gap : float
        Smallest gap between a placed object and its furniture or another object (m).
    turn_margin : float
        Extra clearance of the disk the robot sweeps when it turns with a grasped object (m).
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
    turn_margin: float = 0.01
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
        for name in ("gap", "turn_margin"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ScenarioError(f"pyrobosim option {name} must be non-negative, got {value!r}")
        if self.region_size is not None and not (math.isfinite(self.region_size) and self.region_size > 0):
            raise ScenarioError(f"pyrobosim option region_size must be positive, got {self.region_size!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ScenarioError(f"pyrobosim option seed must be a non-negative integer, got {self.seed!r}")


@dataclass(frozen=True)
class PyrobosimImport:
    """A pyrobosim world read as a scenario, with what the reading did (module docstring).

    Attributes
    ----------
    scenario : Scenario
        The scenario; its task is the rewritten one.
    task : str
        The task as given.
    rewrites : tuple of (str, str)
        Each atom of the given task that was rewritten and what it became.
    warnings : tuple of str
        What the reading left out, merged or found too narrow (also logged).
    path : Path
        The world file.
    seed : int
        The load seed.
    robot_name : str
        The robot used.
    object_locations : mapping of str to str
        The pyrobosim location each object of the scenario started on.
    region_locations : mapping of str to str
        For each region, the pyrobosim location (or room) it stands for.
    """

    scenario: Scenario
    task: str
    rewrites: tuple[tuple[str, str], ...]
    warnings: tuple[str, ...]
    path: Path
    seed: int
    robot_name: str
    object_locations: Mapping[str, str] = field(default_factory=dict)
    region_locations: Mapping[str, str] = field(default_factory=dict)

    def report(self) -> str:
        """The rewrites and warnings, one per line (empty when there are none)."""
        lines = [f"task: {atom} -> {new}" for atom, new in self.rewrites]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)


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
    return [[float(x), float(y)] for x, y in list(coords)[:-1]]


def _parts(geom: BaseGeometry) -> list[Polygon]:
    return [g for g in getattr(geom, "geoms", [geom]) if g.geom_type == "Polygon" and not g.is_empty]


def _simple(geom: BaseGeometry) -> Polygon:
    """The largest polygon of ``geom`` without holes, simplified."""
    parts = _parts(geom)
    poly = Polygon(max(parts, key=lambda g: g.area).exterior).simplify(SIMPLIFY, preserve_topology=True)
    return poly if poly.is_valid else poly.convex_hull


def shutdown_world(world: Any) -> None:
    """Stop a loaded pyrobosim world's robot actions and sensor threads (``World.shutdown``)."""
    with contextlib.suppress(Exception):  # a half-built world may lack parts; nothing else to stop then
        world.shutdown()


def read_pyrobosim(path: str | Path, seed: int = 0) -> Any:
    """pyrobosim's own model of the world file ``path``, loaded with ``seed``, its threads already shut down.

    Raises
    ------
    ScenarioError
        When pyrobosim is not installed, the file is missing or pyrobosim rejects it.
    """
    try:
        from pyrobosim.core import WorldYamlLoader
    except ImportError as exc:  # pragma: no cover - depends on the installed extras
        raise ScenarioError("pyrobosim worlds need the optional extra: pip install 'rip_opt[pyrobosim]'") from exc
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"pyrobosim world file {str(path)!r} does not exist")
    previous = logging.root.manager.disable
    with _seeded(seed):
        try:
            logging.disable(logging.INFO)  # pyrobosim logs every entity it creates
            world = WorldYamlLoader().from_file(str(path))
        except Exception as exc:  # pyrobosim raises plain exceptions of many kinds for bad files
            raise ScenarioError(f"pyrobosim could not load {str(path)!r}: {type(exc).__name__}: {exc}") from exc
        finally:
            logging.disable(previous)
    shutdown_world(world)
    return world


def scaled_controller(radius: float) -> dict[str, float | bool]:
    """The reactive field's margins for a robot of ``radius`` and the carry barriers (module docstring,
    "Controller scale")."""
    return {"field_margin": min(0.1, 0.5 * radius), "lookahead": min(0.05, 0.25 * radius),
            "margin": min(0.02, 0.25 * radius), "carry_barriers": True}


def free_floor(world: Any) -> BaseGeometry:
    """pyrobosim's free floor: the union of room and hallway floors minus the closed hallways' polygons."""
    floors = shapely.union_all([r.polygon for r in world.rooms] + [h.polygon for h in world.hallways])
    closed = [h.closed_polygon for h in world.hallways if not h.is_open]
    return floors.difference(shapely.union_all(closed)) if closed else floors


def _location_of(obj: Any) -> Any:
    parent = obj.parent
    return parent.parent if getattr(parent, "parent", None) is not None and hasattr(parent.parent, "children") \
        else parent


def _nav_points(loc: Any) -> list[tuple[float, float]]:
    poses = list(loc.nav_poses or []) + [n for spawn in getattr(loc, "children", []) for n in spawn.nav_poses or []]
    seen: list[tuple[float, float]] = []
    for p in poses:
        xy = (float(p.x), float(p.y))
        if all(math.dist(xy, q) > 1e-6 for q in seen):
            seen.append(xy)
    return seen


def _squares(points: Sequence[tuple[float, float]], size: float) -> BaseGeometry:
    h = size / 2
    return shapely.union_all([box(x - h, y - h, x + h, y + h) for x, y in points]) if points else Polygon()


def _solid(geom: BaseGeometry, near: BaseGeometry, keep_off: BaseGeometry, inside: BaseGeometry) -> Polygon | None:
    """The largest piece of ``geom`` touching ``near``, holes filled, inside ``inside`` and clear of ``keep_off``."""
    for _ in range(4):
        pieces = [p for p in _parts(geom) if p.intersects(near)]
        if not pieces:
            return None
        filled = Polygon(max(pieces, key=lambda g: g.area).exterior).simplify(SIMPLIFY, preserve_topology=True)
        best = max(_parts(shapely.make_valid(filled).intersection(inside)), key=lambda g: g.area, default=None)
        if best is None:
            return None
        piece = Polygon(best.exterior)
        if keep_off.is_empty or not piece.relate_pattern(keep_off, "T********"):  # the scenario's overlap test
            return piece
        geom = piece.difference(keep_off.buffer(1e-6, join_style="mitre"))
    return None


_ATOM = re.compile(r"\b(grasp|release)\s*\(\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:,\s*([A-Za-z_][A-Za-z0-9_]*)\s*)?\)")


def rewrite_task(task: str, objects: Sequence[str], regions: Sequence[str],
                 categories: Mapping[str, Sequence[str]], region_aliases: Mapping[str, Sequence[str]],
                 unavailable: Mapping[str, str]) -> tuple[str, tuple[tuple[str, str], ...]]:
    """``task`` with pyrobosim's vocabulary expanded into disjunctions over the scenario's names.

    Parameters
    ----------
    task : str
        The task as given.
    objects, regions : sequence of str
        The scenario's object and region names (kept as they are).
    categories : mapping of str to sequence of str
        Category → its objects (``apple`` → ``apple0, gala``).
    region_aliases : mapping of str to sequence of str
        Room, spawn or merged location → the regions it stands for.
    unavailable : mapping of str to str
        Names the import left out → why.

    Returns
    -------
    tuple
        The rewritten task and the ``(atom, replacement)`` pairs, in order of appearance.

    Raises
    ------
    ScenarioError
        When an atom names something the import left out (the reason says why).
    """
    object_set, region_set = set(objects), set(regions)
    rewrites: list[tuple[str, str]] = []

    def objects_of(name: str) -> list[str]:
        if name in object_set:
            return [name]
        if categories.get(name):
            return list(categories[name])
        if name in unavailable:
            raise ScenarioError(f"the task names {name!r}: {unavailable[name]}")
        return [name]  # unknown: the scenario's validation names it

    def regions_of(name: str) -> list[str]:
        if name in region_set:
            return [name] + [r for r in region_aliases.get(name, ()) if r != name]
        if region_aliases.get(name):
            return list(region_aliases[name])
        if name in unavailable:
            raise ScenarioError(f"the task names {name!r}: {unavailable[name]}")
        return [name]

    def replace(match: re.Match[str]) -> str:
        kind, first, second = match.group(1), match.group(2), match.group(3)
        if kind == "grasp" and second is None:
            atoms = [f"grasp({o})" for o in objects_of(first)]
        elif kind == "release" and second is not None:
            atoms = [f"release({o}, {r})" for o in objects_of(first) for r in regions_of(second)]
        else:
            return match.group(0)
        new = atoms[0] if len(atoms) == 1 else "(" + " | ".join(atoms) + ")"
        if new != match.group(0) and new != f"{kind}({first}{', ' + second if second else ''})":
            rewrites.append((match.group(0), new))
        return new

    return _ATOM.sub(replace, task), tuple(rewrites)


def load_pyrobosim_world(path: str | Path, options: PyrobosimOptions | None = None,
                         tables: Mapping[str, Any] | None = None) -> Scenario:
    """:func:`import_pyrobosim_world`'s scenario (module docstring); its warnings are logged.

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
        As :func:`import_pyrobosim_world`.
    """
    imported = import_pyrobosim_world(path, options, tables)
    for message in imported.warnings:
        logger.warning("%s: %s", Path(path).name, message)
    return imported.scenario


def import_pyrobosim_world(path: str | Path, options: PyrobosimOptions | None = None,
                           tables: Mapping[str, Any] | None = None) -> PyrobosimImport:
    """Read the pyrobosim world YAML ``path`` into a validated :class:`Scenario` and a report (module docstring).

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
    PyrobosimImport
        The scenario (named after the world, ``params.name``), the task rewrites and the warnings.

    Raises
    ------
    ScenarioError
        When pyrobosim is not installed, the file is missing or pyrobosim rejects it, the world has no
        room or no robot, the robot stands outside every room and hallway, an object finds no spot that
        passes the placement rule, the task names something left out, or the scenario built is invalid
        (e.g. a task naming an unknown object).
    """
    opts = options or PyrobosimOptions()
    path = Path(path)
    world = read_pyrobosim(path, opts.seed)
    warnings: list[str] = []

    def warn(message: str) -> None:
        warnings.append(message)
        logger.info("%s: %s", path.name, message)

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
    extra = {k: dict(v) if isinstance(v, Mapping) else v for k, v in (tables or {}).items()}
    controller = {**scaled_controller(radius), **extra.get("controller", {})}
    extra["controller"] = controller
    plan_radius = radius + float(controller["field_margin"])

    # ---------------------------------------------------------------- floor, walls, obstacles
    union = free_floor(world)
    parts = _parts(union)
    here = [p for p in parts if p.covers(Point(start[:2]))]
    if not here:
        raise ScenarioError(f"the robot {robot.name!r} at ({start[0]:.2f}, {start[1]:.2f}) stands in no room or "
                            f"hallway of {str(path)!r}")
    area = here[0]
    unavailable: dict[str, str] = {}
    closed_halls = [h.name for h in world.hallways if not h.is_open]
    if len(parts) > 1:
        cut_off = [r.name for r in world.rooms if not r.polygon.representative_point().within(area)]
        why = f"closed hallway(s) {', '.join(closed_halls)}" if closed_halls else "no hallway joins them"
        warn(f"the rooms and hallways fall into {len(parts)} parts ({why}); only the robot's "
             f"({area.area:.2f} of {union.area:.2f} m²) is kept; left out: {', '.join(cut_off) or 'hallway floor'}")
        for name in cut_off:
            unavailable[name] = f"room {name} cannot be reached by {robot.name} ({why})"
    outline = Polygon(area.exterior).simplify(SIMPLIFY, preserve_topology=True)
    obstacles: list[dict[str, Any]] = []
    for k, hole in enumerate(area.interiors):
        island = Polygon(hole).simplify(SIMPLIFY, preserve_topology=True)
        if island.area > 1e-6:
            obstacles.append({"name": f"wall_{k}", "vertices": _ring(island.exterior.coords)})
    walls = shapely.union_all([Polygon(o["vertices"]) for o in obstacles]) if obstacles else Polygon()
    furniture: list[tuple[str, Polygon, Any]] = []
    for loc in world.locations:
        foot = _simple(loc.polygon)
        if not foot.intersects(outline):
            warn(f"location {loc.name} lies outside the robot's part of the world; left out")
            unavailable[loc.name] = f"location {loc.name} lies where {robot.name} cannot go"
            continue
        furniture.append((loc.name, foot, loc))
        obstacles.append({"name": f"{loc.name}_footprint", "vertices": _ring(foot.exterior.coords)})
    for other in world.robots:
        if other is robot:
            continue
        q = other.get_pose()
        disk = Point(float(q.x), float(q.y)).buffer(float(other.radius), quad_segs=8)
        if disk.intersects(outline):
            obstacles.append({"name": f"{other.name}_robot", "vertices": _ring(disk.exterior.coords)})
    geoms = [Polygon(o["vertices"]) for o in obstacles]
    blocked = shapely.union_all(geoms) if geoms else Polygon()
    floor = outline.difference(blocked)

    for hall in world.hallways:
        if hall.is_open and hall.polygon.intersects(area) and float(hall.width) < 2 * plan_radius:
            warn(f"hallway {hall.name} is {hall.width:.2f} m wide; the planning disk of radius {plan_radius:.3f} m "
                 f"(robot {radius:g} + field_margin {controller['field_margin']:g}) needs {2 * plan_radius:.2f} m, "
                 f"{2 * plan_radius - hall.width:.2f} m more: plans do not pass it")

    # ---------------------------------------------------------------- objects kept
    by_location = {name: (foot, loc) for name, foot, loc in furniture}
    kept = []
    for obj in world.objects:
        location = _location_of(obj)
        if location.name not in by_location:
            warn(f"object {obj.name} is on {location.name}, which is left out; the object is left out too")
            unavailable[obj.name] = f"object {obj.name} is on {location.name}, which {robot.name} cannot reach"
            continue
        if not location.is_open:
            warn(f"object {obj.name} is inside {location.name}, which is closed (is_open: false); left out")
            unavailable[obj.name] = (f"object {obj.name} is inside {location.name}, which is closed in the world file "
                                     "(is_open: false); open it there to use it")
            continue
        rho = max(opts.min_object_radius, float(shapely.minimum_bounding_radius(obj.raw_polygon)))
        kept.append((obj, location.name, rho))
    rho_max = max([rho for _, _, rho in kept], default=opts.min_object_radius)
    size = opts.region_size if opts.region_size is not None else max(0.6, 4.0 * (radius + rho_max))

    # ---------------------------------------------------------------- regions
    regions: list[dict[str, Any]] = []
    region_locations: dict[str, str] = {}
    aliases: dict[str, list[str]] = {}
    taken: BaseGeometry = Polygon()
    fits = floor.buffer(-opts.min_object_radius * 1.001)
    inside = outline.buffer(-1e-6, join_style="mitre")  # regions strictly inside Ω, whatever the rounding
    for name, foot, loc in furniture:
        navs = _nav_points(loc)
        if not loc.is_open:
            warn(f"location {name} is closed (is_open: false): no region, nothing can be put in it")
            unavailable[name] = f"location {name} is closed in the world file (is_open: false); open it there to use it"
            continue
        own = floor.union(foot)
        around = _squares(navs, size) if navs else foot.buffer(size / 2, join_style="mitre")
        raw = around.union(foot).intersection(own)
        piece = _solid(raw.difference(taken), foot.buffer(SIMPLIFY), taken, inside)
        if piece is not None and piece.intersects(fits):
            regions.append({"name": name, "vertices": _ring(piece.exterior.coords)})
            region_locations[name] = name
            taken = taken.union(piece)
            continue
        host = next((r["name"] for r in regions
                     if any(Polygon(r["vertices"]).buffer(1e-6).covers(Point(p)) for p in navs)), None)
        if host is None and regions:
            host = min(regions, key=lambda r: Polygon(r["vertices"]).distance(foot))["name"]
        if host is None:
            warn(f"location {name} leaves no room for an object on the floor beside it; it gets no region")
            unavailable[name] = f"location {name} leaves no room for an object beside it"
            continue
        warn(f"location {name}: its region falls inside {host}'s (navigation poses "
             f"{', '.join(f'({x:.2f}, {y:.2f})' for x, y in navs) or 'none'}); release(o, {name}) reads as "
             f"release(o, {host})")
        aliases[name] = [host]
    location_names = {name for name, _, _ in furniture}
    for loc_name, _foot, loc in furniture:
        targets = aliases.get(loc_name, [loc_name] if loc_name in region_locations else [])
        for spawn in getattr(loc, "children", []):
            if spawn.name not in location_names and targets:
                aliases[spawn.name] = list(targets)
    for room in world.rooms:
        if room.name in unavailable:
            continue
        if room.name in location_names:
            warn(f"room {room.name} has the name of a location; the name means the location")
            continue
        navs = [(float(p.x), float(p.y)) for p in (room.nav_poses or [])] or [
            (room.centroid[0], room.centroid[1]) if hasattr(room, "centroid") else
            (room.polygon.centroid.x, room.polygon.centroid.y)]
        raw = _squares(navs, size).intersection(floor).intersection(room.polygon)
        piece = _solid(raw.difference(taken), shapely.MultiPoint(navs).buffer(size / 2), taken, inside)
        members = [name for name, _, loc in furniture if name in region_locations and loc.parent is room]
        members += [a for name, _, loc in furniture if loc.parent is room for a in aliases.get(name, [])]
        if piece is not None and piece.intersects(fits):
            regions.append({"name": room.name, "vertices": _ring(piece.exterior.coords)})
            region_locations[room.name] = room.name
            taken = taken.union(piece)
        if members:
            aliases[room.name] = list(dict.fromkeys(members))
        elif room.name not in region_locations:
            warn(f"room {room.name} has no region (no free spot at its navigation poses, no open location)")

    # ---------------------------------------------------------------- objects placed
    start_disk = Point(start[:2]).buffer(plan_radius + opts.gap)
    doors = [h.polygon.buffer(2 * plan_radius + rho_max) for h in world.hallways if h.is_open]
    put_downs = [Polygon(r["vertices"]).buffer(rho_max + opts.gap) for r in regions if r["name"] in location_names]
    avoid = shapely.union_all([start_disk, *doors, *put_downs])
    placer = _Placer(outline, geoms, radius, plan_radius, opts.gap, opts.turn_margin)
    objects: list[dict[str, Any]] = []
    object_locations: dict[str, str] = {}
    for obj, location_name, rho in kept:
        foot, _ = by_location[location_name]
        near = np.array([obj.pose.x, obj.pose.y])
        spot = placer.place(foot, near, rho, avoid)
        if spot is None:
            spot = placer.place(foot, near, rho, start_disk)
        if spot is None:
            raise ScenarioError(f"object {obj.name!r} finds no spot on the floor next to {location_name!r} where the "
                                f"planner can grasp it (planning disk {plan_radius:.3f} m) and the robot can turn with "
                                "it without touching anything")
        placer.add(spot, rho)
        var = opts.prior_std ** 2
        objects.append({"name": obj.name, "radius": rho, "position": spot.tolist(), "prior_mean": spot.tolist(),
                        "prior_cov": [[var, 0.0], [0.0, var]]})
        object_locations[obj.name] = location_name

    # ---------------------------------------------------------------- task
    categories: dict[str, list[str]] = {}
    for obj, _loc, _rho in kept:
        categories.setdefault(str(obj.category), []).append(obj.name)
    for obj in world.objects:
        if obj.name in unavailable and str(obj.category) not in categories:
            unavailable.setdefault(str(obj.category), f"every object of category {obj.category} is left out "
                                                      f"({unavailable[obj.name]})")
    task, rewrites = rewrite_task(opts.task, [o["name"] for o in objects], [r["name"] for r in regions],
                                  categories, aliases, unavailable)

    v_max, omega_max = (float(v) for v in np.asarray(robot.dynamics.vel_limits, dtype=float)[[0, 2]])
    v_max = v_max if math.isfinite(v_max) and v_max > 0 else opts.v_max
    omega_max = omega_max if math.isfinite(omega_max) and omega_max > 0 else opts.omega_max
    data: dict[str, Any] = {
        "name": str(world.name),
        "description": f"pyrobosim world {path.name}: {len(world.rooms)} rooms, {len(world.hallways)} hallways.",
        "workspace": {"boundary": _ring(outline.exterior.coords), "obstacles": obstacles},
        "regions": regions,
        "objects": objects,
        "robot": {"start": list(start), "radius": radius, "v_max": v_max, "omega_max": omega_max,
                  "sensing_range": opts.sensing_range},
        "task": {"ltl": task},
    }
    mission = dict(extra.pop("mission", {}))
    bound = DT_FRACTION * radius / v_max
    mission.setdefault("dt", min(0.05, math.floor(bound * 1000) / 1000))
    data["mission"] = mission
    data.update(extra)
    scenario = parse_scenario(data, default_name=str(world.name))
    del walls
    return PyrobosimImport(scenario, opts.task, rewrites, tuple(warnings), path, opts.seed, robot.name,
                           object_locations, region_locations)


class _Placer:
    """The placement rule of the module docstring: spots for objects, one after the other."""

    def __init__(self, outline: Polygon, obstacles: Sequence[BaseGeometry], radius: float, plan_radius: float,
                 gap: float, turn_margin: float) -> None:
        self.outline = outline
        self.obstacles = list(obstacles)
        self.r = radius
        self.R = plan_radius
        self.gap = gap
        self.turn_margin = turn_margin
        self.placed: list[tuple[np.ndarray, float]] = []
        self.zones: list[BaseGeometry] = []
        angles = 2 * math.pi * np.arange(PLACEMENT_DIRECTIONS) / PLACEMENT_DIRECTIONS
        self.u = np.column_stack([np.cos(angles), np.sin(angles)])

    def _disks(self, grow: float = 0.0) -> list[BaseGeometry]:
        return [Point(p).buffer(rho + grow, quad_segs=16) for p, rho in self.placed]

    def _space(self, radius: float, grow: float = 0.0) -> FreeSpace:
        return FreeSpace(self.outline, [*self.obstacles, *self._disks(grow)], radius)

    def grasp_directions(self, p: np.ndarray, rho: float, space: FreeSpace) -> np.ndarray:
        """Which directions ``u`` put the planner's grasp point ``p + (R + ρ)u`` in the planning free space."""
        return space.contains(p + (self.R + rho) * self.u)

    def place(self, foot: Polygon, near: np.ndarray, rho: float, avoid: BaseGeometry) -> np.ndarray | None:
        """The first spot, ring by ring and nearest ``near`` first, whose turn is clean from at least
        :data:`CLEAN_FRACTION` of its grasp directions; else the spot with the largest such fraction."""
        body = self._space(rho, grow=self.gap)
        plan = self._space(self.R)
        turn = self._space(self.r + 2 * rho + self.turn_margin)
        earlier = [(p + (self.R + rho_j) * self.u, plan.contains(p + (self.R + rho_j) * self.u))
                   for p, rho_j in self.placed]
        best: tuple[float, np.ndarray | None] = (0.0, None)
        for k in range(PLACEMENT_RINGS):
            ring = foot.buffer(rho + self.gap + k * PLACEMENT_STEP, quad_segs=16).exterior
            n = max(16, int(ring.length / PLACEMENT_STEP))
            pts = shapely.get_coordinates(ring.interpolate(np.linspace(0, 1, n, endpoint=False), normalized=True))
            ok = body.contains(pts) & ~shapely.intersects_xy(avoid, pts[:, 0], pts[:, 1])
            for z in self.zones:
                ok &= shapely.distance(z, shapely.points(pts)) >= rho
            pts = pts[ok][np.argsort(np.linalg.norm(pts[ok] - near, axis=1))]
            if not len(pts):
                continue
            score = self.clean_fractions(pts, rho, plan, turn, earlier)
            first = np.flatnonzero(score >= CLEAN_FRACTION)
            if first.size:
                return np.asarray(pts[first[0]], dtype=float)
            top = int(np.argmax(score))
            if score[top] > best[0]:
                best = (float(score[top]), np.asarray(pts[top], dtype=float))
        return best[1]

    def clean_fractions(self, pts: np.ndarray, rho: float, plan: FreeSpace, turn: FreeSpace,
                        earlier: Sequence[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        """For each candidate centre, the fraction of the planner's grasp directions from which the robot
        turns with the object without touching anything; 0 when there is none or the spot takes the last
        planner grasp point of an object placed before."""
        m, d = len(pts), len(self.u)
        valid = plan.contains((pts[:, None, :] + (self.R + rho) * self.u[None]).reshape(-1, 2)).reshape(m, d)
        clean = turn.contains((pts[:, None, :] + (self.r + rho) * self.u[None]).reshape(-1, 2)).reshape(m, d)
        count = valid.sum(axis=1)
        score = np.where(count > 0, (valid & clean).sum(axis=1) / np.maximum(count, 1), 0.0)
        for grasp_pts, free in earlier:
            far = np.linalg.norm(grasp_pts[None, :, :] - pts[:, None, :], axis=2) > self.R + rho
            score = np.where((far & free[None, :]).any(axis=1), score, 0.0)
        return score

    def clean_directions(self, c: np.ndarray, rho: float) -> np.ndarray:
        """The grasp directions around ``c`` that pass the planner's check and from which the turn is clean."""
        valid = self.grasp_directions(c, rho, self._space(self.R))
        clean = self._space(self.r + 2 * rho + self.turn_margin).contains(c + (self.r + rho) * self.u)
        return valid & clean

    def add(self, c: np.ndarray, rho: float) -> None:
        stands = c + (self.r + rho) * self.u[self.clean_directions(c, rho)]
        self.zones.append(shapely.union_all([Point(s).buffer(self.r + 2 * rho + self.turn_margin, quad_segs=8)
                                             for s in stands]).difference(Point(c).buffer(rho, quad_segs=16)))
        self.placed.append((np.asarray(c, dtype=float), rho))


def write_pyrobosim_world(imported: PyrobosimImport, out: str | Path, robot_pose: Sequence[float],
                          released: Mapping[str, tuple[str, Sequence[float]]]) -> Path:
    """Write the state after a run as a pyrobosim world YAML that pyrobosim's loader reads back.

    The world is the file ``imported`` was read from (same seed, so pyrobosim's names and sampled
    poses are the same), with the robot at ``robot_pose`` and every object of ``released`` put on the
    location its region stands for (a room's region: the open location of that room nearest to the
    object), on that location's spawn nearest to the object's final position, at a pose pyrobosim samples
    there (seeded; pyrobosim's loader rejects objects that overlap).  Objects not released stay where the
    world file had them.

    Parameters
    ----------
    imported : PyrobosimImport
        The import the run started from.
    out : str or Path
        The YAML file to write.
    robot_pose : sequence of float
        ``(x, y, ψ)`` of the robot at the end.
    released : mapping of str to (str, sequence of float)
        Object name → (region it was last released in, its final ``(x, y)``).

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    OSError
        When the file cannot be written.
    """
    from pyrobosim.core import WorldYamlWriter
    from pyrobosim.utils.pose import Pose

    world = read_pyrobosim(imported.path, imported.seed)
    try:
        robot = world.get_robot_by_name(imported.robot_name)
        x, y, psi = (float(v) for v in robot_pose)
        robot.set_pose(Pose(x=x, y=y, yaw=psi))
        for name, (region, position) in released.items():
            obj = world.get_object_by_name(name)
            target = imported.region_locations.get(region)
            room = world.get_room_by_name(target) if target in world.get_room_names() else None
            loc = world.get_location_by_name(target) if target is not None and room is None else None
            if room is not None:
                options = [lo for lo in world.locations if lo.parent is room and lo.is_open and lo.children]
                loc = min(options, key=lambda lo: lo.polygon.distance(Point(position)), default=None)
            if obj is None or loc is None or not loc.children:
                continue
            spawn = min(loc.children, key=lambda s: s.polygon.distance(Point(position)))
            with _seeded(imported.seed):  # pyrobosim samples a pose on the spawn that its loader accepts
                world.update_object(obj, loc=spawn)
        out = Path(out)
        WorldYamlWriter().to_file(world, out)
    finally:
        shutdown_world(world)
    return out
