"""Scenarios: the whole problem instance, loaded from TOML with strict validation (DESIGN §9).

A scenario file has the tables ``[workspace]`` (``boundary``, ``[[workspace.obstacles]]`` = the known
map), ``[[unknown_obstacles]]`` (truth only), ``[[regions]]``, ``[[objects]]``, ``[robot]``,
``[task]`` and the optional parameter tables ``[planner]``, ``[refine]``, ``[controller]`` and
``[mission]``.  Every error names the entry at fault, e.g. ``objects[0].prior_cov``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from shapely.geometry import Point

from rip_opt.errors import GeometryError, ParameterError, ScenarioError
from rip_opt.params import from_table
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams
from rip_opt.world.shapes import (
    CircleObstacle,
    EllipseObstacle,
    MovableObject,
    Obstacle,
    PolygonObstacle,
    Region,
)
from rip_opt.world.workspace import Workspace

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class RobotSpec:
    """The robot: start pose ``(x, y, ψ)``, disk radius, input limits and camera parameters.

    Parameters
    ----------
    start_pose : (float, float, float)
        ``(x, y, ψ)`` at the start (m, m, rad).
    radius : float
        Disk radius ``r`` (m).
    v_max, omega_max : float
        Bounds on ``|v|`` (m/s) and ``|ω|`` (rad/s).
    sensing_range : float
        Range of the camera and of the range sensor (m).
    sigma0, kappa : float
        Camera noise ``σ(d) = σ0 + κ d`` (see :class:`rip_opt.Camera`).

    Raises
    ------
    ScenarioError
        For non-positive or non-finite values.
    """

    start_pose: tuple[float, float, float]
    radius: float
    v_max: float
    omega_max: float
    sensing_range: float
    sigma0: float = 0.01
    kappa: float = 0.05

    def __post_init__(self) -> None:
        for name in ("radius", "v_max", "omega_max", "sensing_range", "sigma0"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ScenarioError(f"robot.{name} must be positive and finite, got {value}")
        if not (math.isfinite(self.kappa) and self.kappa >= 0):
            raise ScenarioError(f"robot.kappa must be non-negative and finite, got {self.kappa}")


@dataclass(frozen=True)
class Scenario:
    """A complete problem instance: world, truth, robot, task and parameters.

    Parameters
    ----------
    name : str
        The scenario's name.
    workspace : Workspace
        Boundary, known obstacles and regions (what the robot is given).
    unknown_obstacles : tuple of Obstacle
        The obstacles of the truth the robot must discover.
    objects : tuple of MovableObject
        The movable objects with their truth and priors.
    robot : RobotSpec
        The robot.
    task : str
        The LTL task.
    description : str
        One line saying what the scenario shows.
    planner, refine, controller, mission : TreePlannerParams, RefineParams, ControllerParams, MissionParams
        The parameter tables.
    """

    name: str
    workspace: Workspace
    unknown_obstacles: tuple[Obstacle, ...]
    objects: tuple[MovableObject, ...]
    robot: RobotSpec
    task: str
    description: str = ""
    planner: TreePlannerParams = field(default_factory=TreePlannerParams)
    refine: RefineParams = field(default_factory=RefineParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    mission: MissionParams = field(default_factory=MissionParams)

    @property
    def all_obstacles(self) -> tuple[Obstacle, ...]:
        """Known and unknown obstacles: the true world."""
        return (*self.workspace.obstacles, *self.unknown_obstacles)

    def object(self, name: str) -> MovableObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise ScenarioError(f"unknown object {name!r}; known objects: {[o.name for o in self.objects]}")

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    @property
    def region_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.workspace.regions)


# --------------------------------------------------------------------------- parsing helpers

_TOP_KEYS = {"name", "description", "workspace", "unknown_obstacles", "regions", "objects", "robot", "task",
             "planner", "refine", "controller", "mission"}
_TOP_REQUIRED = {"workspace", "objects", "robot", "task"}


def _table(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where}: expected a table, got {type(value).__name__}")
    return value


def _keys(table: Mapping[str, Any], where: str, required: set[str], optional: set[str]) -> None:
    unknown = sorted(set(table) - required - optional)
    if unknown:
        raise ScenarioError(
            f"{where}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(sorted(required | optional))}")
    missing = sorted(required - set(table))
    if missing:
        raise ScenarioError(f"{where}: missing required key(s) {', '.join(missing)}")


def _number(value: Any, where: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where}: expected a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ScenarioError(f"{where}: must be finite, got {value!r}")
    if positive and out <= 0:
        raise ScenarioError(f"{where}: must be positive, got {value!r}")
    return out


def _vector(value: Any, where: str, length: int) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != length:
        raise ScenarioError(f"{where}: expected a list of {length} numbers, got {value!r}")
    return tuple(_number(v, f"{where}[{k}]") for k, v in enumerate(value))


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < 3:
        raise ScenarioError(f"{where}: expected a list of at least 3 [x, y] points")
    return tuple(_vector(p, f"{where}[{k}]", 2) for k, p in enumerate(value))  # type: ignore[misc]


def _string(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ScenarioError(f"{where}: expected a non-empty string, got {value!r}")
    return value


def _obstacle(entry: Any, where: str, default_familiar: bool) -> Obstacle:
    entry = _table(entry, where)
    kind = entry.get("type", "polygon")
    try:
        if kind == "polygon":
            _keys(entry, where, {"name", "vertices"}, {"type", "familiar"})
            familiar = entry.get("familiar", default_familiar)
            if not isinstance(familiar, bool):
                raise ScenarioError(f"{where}.familiar: expected true or false, got {familiar!r}")
            poly = PolygonObstacle(_string(entry["name"], f"{where}.name"),
                                   _points(entry["vertices"], f"{where}.vertices"), familiar)
            if not familiar and not poly.is_convex:
                raise ScenarioError(f"{where}: an obstacle that is not familiar must be convex "
                                    "(only strongly convex unknown shapes are seen through range rays)")
            return poly
        if kind == "circle":
            _keys(entry, where, {"name", "center", "radius"}, {"type"})
            return CircleObstacle(_string(entry["name"], f"{where}.name"),
                                  _vector(entry["center"], f"{where}.center", 2),  # type: ignore[arg-type]
                                  _number(entry["radius"], f"{where}.radius", positive=True))
        if kind == "ellipse":
            _keys(entry, where, {"name", "center", "semi_axes"}, {"type", "angle"})
            return EllipseObstacle(_string(entry["name"], f"{where}.name"),
                                   _vector(entry["center"], f"{where}.center", 2),  # type: ignore[arg-type]
                                   _vector(entry["semi_axes"], f"{where}.semi_axes", 2),  # type: ignore[arg-type]
                                   _number(entry.get("angle", 0.0), f"{where}.angle"))
    except GeometryError as exc:
        raise ScenarioError(f"{where}: {exc}") from exc
    raise ScenarioError(f"{where}.type: expected 'polygon', 'circle' or 'ellipse', got {kind!r}")


def _list_of_tables(value: Any, where: str) -> list[Any]:
    if not isinstance(value, list):
        raise ScenarioError(f"{where}: expected an array of tables ([[{where}]])")
    return value


def _params(cls: type, data: Mapping[str, Any], key: str) -> Any:
    try:
        return from_table(cls, _table(data.get(key, {}), key), key)
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from exc


def parse_scenario(data: Mapping[str, Any], default_name: str = "scenario") -> Scenario:
    """Build and validate a :class:`Scenario` from a parsed TOML document."""
    _keys(data, "scenario", _TOP_REQUIRED, _TOP_KEYS - _TOP_REQUIRED)
    name = _string(data.get("name", default_name), "name")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError("description: expected a string")

    ws_table = _table(data["workspace"], "workspace")
    _keys(ws_table, "workspace", {"boundary"}, {"obstacles"})
    boundary = _points(ws_table["boundary"], "workspace.boundary")
    known = tuple(_obstacle(o, f"workspace.obstacles[{k}]", True)
                  for k, o in enumerate(_list_of_tables(ws_table.get("obstacles", []), "workspace.obstacles")))
    unknown = tuple(_obstacle(o, f"unknown_obstacles[{k}]", True)
                    for k, o in enumerate(_list_of_tables(data.get("unknown_obstacles", []), "unknown_obstacles")))

    regions = []
    for k, entry in enumerate(_list_of_tables(data.get("regions", []), "regions")):
        where = f"regions[{k}]"
        entry = _table(entry, where)
        _keys(entry, where, {"name", "vertices"}, set())
        try:
            region_name = _string(entry["name"], f"{where}.name")
            regions.append(Region(region_name, _points(entry["vertices"], f"{where}.vertices")))
        except GeometryError as exc:
            raise ScenarioError(f"{where}: {exc}") from exc
    try:
        workspace = Workspace(boundary, known, tuple(regions))
    except GeometryError as exc:
        raise ScenarioError(f"workspace: {exc}") from exc

    objects = []
    for k, entry in enumerate(_list_of_tables(data["objects"], "objects")):
        where = f"objects[{k}]"
        entry = _table(entry, where)
        _keys(entry, where, {"name", "radius", "position", "prior_mean", "prior_cov"}, set())
        cov = entry["prior_cov"]
        if not isinstance(cov, list) or len(cov) != 2:
            raise ScenarioError(f"{where}.prior_cov: expected a 2x2 matrix [[a, b], [b, c]]")
        cov_rows = tuple(_vector(row, f"{where}.prior_cov[{r}]", 2) for r, row in enumerate(cov))
        try:
            obj = MovableObject(
                _string(entry["name"], f"{where}.name"),
                _number(entry["radius"], f"{where}.radius", positive=True),
                _vector(entry["position"], f"{where}.position", 2),  # type: ignore[arg-type]
                _vector(entry["prior_mean"], f"{where}.prior_mean", 2),  # type: ignore[arg-type]
                cov_rows,  # type: ignore[arg-type]
            )
        except GeometryError as exc:
            raise ScenarioError(f"{where}: {exc}") from exc
        _check_spd(obj.prior_cov, f"{where}.prior_cov")
        objects.append(obj)

    robot_table = _table(data["robot"], "robot")
    _keys(robot_table, "robot", {"start", "radius", "v_max", "omega_max", "sensing_range"}, {"sigma0", "kappa"})
    robot = RobotSpec(
        start_pose=_vector(robot_table["start"], "robot.start", 3),  # type: ignore[arg-type]
        radius=_number(robot_table["radius"], "robot.radius", positive=True),
        v_max=_number(robot_table["v_max"], "robot.v_max", positive=True),
        omega_max=_number(robot_table["omega_max"], "robot.omega_max", positive=True),
        sensing_range=_number(robot_table["sensing_range"], "robot.sensing_range", positive=True),
        sigma0=_number(robot_table.get("sigma0", 0.01), "robot.sigma0", positive=True),
        kappa=_number(robot_table.get("kappa", 0.05), "robot.kappa"),
    )

    task_table = _table(data["task"], "task")
    _keys(task_table, "task", {"ltl"}, set())
    task = _string(task_table["ltl"], "task.ltl")

    scenario = Scenario(
        name=name,
        workspace=workspace,
        unknown_obstacles=unknown,
        objects=tuple(objects),
        robot=robot,
        task=task,
        description=description,
        planner=_params(TreePlannerParams, data, "planner"),
        refine=_params(RefineParams, data, "refine"),
        controller=_params(ControllerParams, data, "controller"),
        mission=_params(MissionParams, data, "mission"),
    )
    validate_scenario(scenario)
    return scenario


def _check_spd(cov: tuple[tuple[float, float], tuple[float, float]], where: str) -> None:
    (a, b), (c, d) = cov
    if abs(b - c) > 1e-12 * max(1.0, abs(b), abs(c)):
        raise ScenarioError(f"{where}: prior covariance must be symmetric, got off-diagonals {b} and {c}")
    if not (a > 0 and a * d - b * c > 0):
        raise ScenarioError(f"{where}: prior covariance must be positive definite, got {[list(cov[0]), list(cov[1])]}")


def validate_scenario(scenario: Scenario) -> None:
    """Consistency checks across entries: unique names, nothing starting inside an obstacle, etc."""
    outline = scenario.workspace.boundary_geometry
    names: dict[str, str] = {}
    entries: list[tuple[str, str]] = [
        *((o.name, f"obstacle {o.name!r}") for o in scenario.all_obstacles),
        *((r.name, f"region {r.name!r}") for r in scenario.workspace.regions),
        *((o.name, f"object {o.name!r}") for o in scenario.objects),
    ]
    for name, what in entries:
        if name in names:
            raise ScenarioError(f"duplicate name {name!r}: used by {names[name]} and {what}")
        names[name] = what
    obstacles = scenario.all_obstacles
    for k, obj in enumerate(scenario.objects):
        disk = obj.geometry
        if not outline.contains(disk):
            raise ScenarioError(
                f"objects[{k}] ({obj.name!r}): the object at {obj.true_position} is not inside the workspace")
        for obstacle in obstacles:
            if disk.intersects(obstacle.geometry):
                raise ScenarioError(
                    f"objects[{k}] ({obj.name!r}): the object at {obj.true_position} overlaps obstacle "
                    f"{obstacle.name!r}; move it into free space")
        for other in scenario.objects[:k]:
            if disk.intersects(other.geometry):
                raise ScenarioError(f"objects[{k}] ({obj.name!r}) overlaps object {other.name!r}; separate them")
    x, y, _ = scenario.robot.start_pose
    robot_disk = Point(x, y).buffer(scenario.robot.radius)
    if not outline.contains(robot_disk):
        raise ScenarioError(f"robot.start: the robot disk at ({x}, {y}) is not inside the workspace")
    for obstacle in obstacles:
        if robot_disk.intersects(obstacle.geometry):
            raise ScenarioError(f"robot.start: the robot at ({x}, {y}) overlaps obstacle {obstacle.name!r}")
    for obj in scenario.objects:
        if robot_disk.intersects(obj.geometry):
            raise ScenarioError(f"robot.start: the robot at ({x}, {y}) overlaps object {obj.name!r}")


# --------------------------------------------------------------------------- loading

SCENARIO_PACKAGE = "rip_opt.world.scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Names of the built-in scenarios with their one-line descriptions.

    Returns
    -------
    dict of str to str
        Name → description, sorted by name.
    """
    out = {}
    for entry in sorted(resources.files(SCENARIO_PACKAGE).iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[entry.name[:-5]] = str(data.get("description", "")).strip().splitlines()[0:1][0] if data.get(
                "description") else ""
    return out


def loads_scenario(text: str, name: str = "scenario") -> Scenario:
    """Parse a scenario from TOML text."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{name}: not valid TOML: {exc}") from exc
    return parse_scenario(data, default_name=name)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name (see :func:`builtin_scenarios`) or a TOML file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name or the path of a ``.toml`` file.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        For an unknown name, a missing file, or a file that is not a valid scenario (the message
        names the entry).
    """
    if not isinstance(name_or_path, (str, Path)):
        raise ScenarioError(f"a scenario is a built-in name or a .toml path, got {type(name_or_path).__name__}")
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(f"scenario file {str(path)!r} does not exist")
        return loads_scenario(path.read_text(encoding="utf-8"), name=path.stem)
    resource = resources.files(SCENARIO_PACKAGE).joinpath(f"{name_or_path}.toml")
    if not resource.is_file():
        known = ", ".join(builtin_scenarios())
        raise ScenarioError(f"unknown scenario {str(name_or_path)!r}: give a .toml path or one of: {known}")
    return loads_scenario(resource.read_text(encoding="utf-8"), name=str(name_or_path))
