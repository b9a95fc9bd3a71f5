"""Reading scenarios: TOML text or a parsed table into a :class:`~rip_opt.world.scenario_model.Scenario`
(strict keys and types, every error a :class:`~rip_opt.errors.ScenarioError` naming the entry), and the
built-in scenario files."""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rip_opt.errors import GeometryError, ParameterError, ScenarioError
from rip_opt.formulations._validation import clip as _clip
from rip_opt.params import from_table
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams
from rip_opt.world.files import regular_file
from rip_opt.world.scenario_checks import _check_spd, validate_scenario
from rip_opt.world.scenario_model import (
    MAX_DESCRIPTION,
    MAX_FILE_BYTES,
    MAX_NAME,
    MAX_OBJECTS,
    MAX_OBSTACLES,
    MAX_REGIONS,
    MAX_ROBOTS,
    MAX_SCENARIO_NAME,
    MAX_TASK_LENGTH,
    MAX_VERTICES,
    PriorCorrelation,
    RobotSpec,
    Scenario,
    TeamRobot,
    _coordinate,
    _number,
    _show,
)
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



_TOP_KEYS = {"name", "description", "workspace", "unknown_obstacles", "regions", "objects", "robot", "task",
             "planner", "refine", "controller", "mission", "prior_correlations", "robots", "team_size"}
_TOP_REQUIRED = {"workspace", "objects", "robot", "task"}


def _table(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"{where}: expected a table, got {type(value).__name__}")
    return value


def _keys(table: Mapping[str, Any], where: str, required: set[str], optional: set[str]) -> None:
    unknown = sorted(str(k) for k in set(table) - required - optional)
    if unknown:
        allowed = ", ".join(sorted(required | optional))
        raise ScenarioError(f"{where}: unknown key(s) {_clip(', '.join(unknown), 200)}; allowed: {allowed}")
    missing = sorted(required - set(table))
    if missing:
        raise ScenarioError(f"{where}: missing required key(s) {', '.join(missing)}")


def _vector(value: Any, where: str, length: int, coordinates: bool = False) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != length:
        raise ScenarioError(f"{where}: expected a list of {length} numbers, got {_show(value)}")
    out = tuple(_number(v, f"{where}[{k}]") for k, v in enumerate(value))
    if coordinates:
        for k, v in enumerate(out):
            _coordinate(v, f"{where}[{k}]")
    return out


def _pair(value: Any, where: str, coordinates: bool = False) -> tuple[float, float]:
    """A list of two numbers as an ``(x, y)`` pair (coordinates bounded when ``coordinates``)."""
    x, y = _vector(value, where, 2, coordinates=coordinates)
    return x, y


def _matrix2(rows: list[Any], where: str) -> tuple[tuple[float, float], tuple[float, float]]:
    """A 2 × 2 matrix given as two rows of two numbers (the caller checked there are two rows)."""
    return _pair(rows[0], f"{where}[0]"), _pair(rows[1], f"{where}[1]")


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < 3:
        raise ScenarioError(f"{where}: expected a list of at least 3 [x, y] points")
    if len(value) > MAX_VERTICES:
        raise ScenarioError(f"{where}: {len(value)} vertices, at most {MAX_VERTICES} allowed; simplify the polygon")
    return tuple(_pair(p, f"{where}[{k}]", coordinates=True) for k, p in enumerate(value))


_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def _string(value: Any, where: str, max_length: int = MAX_NAME, single_line: bool = True) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ScenarioError(f"{where}: expected a non-empty string, got {_show(value)}")
    if len(value) > max_length:
        raise ScenarioError(f"{where}: {len(value)} characters, at most {max_length} allowed")
    if single_line and _CONTROL.search(value):
        raise ScenarioError(f"{where}: control characters (newline, tab, ...) are not allowed, got {_show(value)}")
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
                                  _pair(entry["center"], f"{where}.center", coordinates=True),
                                  _number(entry["radius"], f"{where}.radius", positive=True))
        if kind == "ellipse":
            _keys(entry, where, {"name", "center", "semi_axes"}, {"type", "angle"})
            return EllipseObstacle(_string(entry["name"], f"{where}.name"),
                                   _pair(entry["center"], f"{where}.center", coordinates=True),
                                   _pair(entry["semi_axes"], f"{where}.semi_axes"),
                                   _number(entry.get("angle", 0.0), f"{where}.angle"))
    except GeometryError as exc:
        raise ScenarioError(f"{where}: {exc}") from exc
    raise ScenarioError(f"{where}.type: expected 'polygon', 'circle' or 'ellipse', got {kind!r}")


def _list_of_tables(value: Any, where: str, limit: int) -> list[Any]:
    if not isinstance(value, list):
        raise ScenarioError(f"{where}: expected an array of tables ([[{where}]])")
    if len(value) > limit:
        raise ScenarioError(f"{where}: {len(value)} entries, at most {limit} allowed")
    return value


def _params(cls: type, data: Mapping[str, Any], key: str) -> Any:
    try:
        return from_table(cls, _table(data.get(key, {}), key), key)
    except ParameterError as exc:
        raise ScenarioError(str(exc)) from exc


def parse_scenario(data: Mapping[str, Any], default_name: str = "scenario") -> Scenario:
    """Build and validate a :class:`Scenario` from a parsed TOML document."""
    if "robots" in data and "robot" not in data:  # a team: [[robots]] stands for [robot]
        _keys(data, "scenario", _TOP_REQUIRED - {"robot"}, _TOP_KEYS - _TOP_REQUIRED)
    else:
        _keys(data, "scenario", _TOP_REQUIRED, _TOP_KEYS - _TOP_REQUIRED)
    if "robots" in data and "robot" in data:
        raise ScenarioError("scenario: give either one [robot] or a team of [[robots]], not both")
    name = _string(data.get("name", default_name), "name", MAX_SCENARIO_NAME)
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError("description: expected a string")
    if len(description) > MAX_DESCRIPTION:
        raise ScenarioError(f"description: {len(description)} characters, at most {MAX_DESCRIPTION} allowed")

    ws_table = _table(data["workspace"], "workspace")
    _keys(ws_table, "workspace", {"boundary"}, {"obstacles"})
    boundary = _points(ws_table["boundary"], "workspace.boundary")
    known = tuple(_obstacle(o, f"workspace.obstacles[{k}]", True)
                  for k, o in enumerate(_list_of_tables(ws_table.get("obstacles", []), "workspace.obstacles",
                                                 MAX_OBSTACLES)))
    unknown = tuple(_obstacle(o, f"unknown_obstacles[{k}]", True)
                    for k, o in enumerate(_list_of_tables(data.get("unknown_obstacles", []), "unknown_obstacles",
                                                   MAX_OBSTACLES)))

    regions = []
    for k, entry in enumerate(_list_of_tables(data.get("regions", []), "regions", MAX_REGIONS)):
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
    for k, entry in enumerate(_list_of_tables(data["objects"], "objects", MAX_OBJECTS)):
        where = f"objects[{k}]"
        entry = _table(entry, where)
        _keys(entry, where, {"name", "radius", "position", "prior_mean", "prior_cov"}, set())
        cov = entry["prior_cov"]
        if not isinstance(cov, list) or len(cov) != 2:
            raise ScenarioError(f"{where}.prior_cov: expected a 2x2 matrix [[a, b], [b, c]]")
        cov_rows = _matrix2(cov, f"{where}.prior_cov")
        try:
            obj = MovableObject(
                _string(entry["name"], f"{where}.name"),
                _number(entry["radius"], f"{where}.radius", positive=True),
                _pair(entry["position"], f"{where}.position", coordinates=True),
                _pair(entry["prior_mean"], f"{where}.prior_mean", coordinates=True),
                cov_rows,
            )
        except GeometryError as exc:
            raise ScenarioError(f"{where}: {exc}") from exc
        _check_spd(obj.prior_cov, f"{where}.prior_cov")
        objects.append(obj)

    correlations = []
    for k, entry in enumerate(_list_of_tables(data.get("prior_correlations", []), "prior_correlations",
                                              MAX_OBJECTS * (MAX_OBJECTS - 1) // 2)):
        where = f"prior_correlations[{k}]"
        entry = _table(entry, where)
        _keys(entry, where, {"objects", "cov"}, set())
        pair = entry["objects"]
        if not (isinstance(pair, list) and len(pair) == 2):
            raise ScenarioError(f"{where}.objects: expected two object names [\"a\", \"b\"], got {_show(pair)}")
        names_pair = (_string(pair[0], f"{where}.objects[0]"), _string(pair[1], f"{where}.objects[1]"))
        block = entry["cov"]
        if not isinstance(block, list) or len(block) != 2:
            raise ScenarioError(f"{where}.cov: expected a 2x2 matrix [[a, b], [c, d]] (the cross-covariance)")
        correlations.append(PriorCorrelation(names_pair, _matrix2(block, f"{where}.cov")))

    team: tuple[TeamRobot, ...] = ()
    if "robots" in data:
        entries = data["robots"]
        if not isinstance(entries, list) or not entries:
            raise ScenarioError("robots: expected one or more [[robots]] tables")
        if len(entries) > MAX_ROBOTS:
            raise ScenarioError(f"robots: {len(entries)} robots, at most {MAX_ROBOTS} allowed")
        team = tuple(_team_robot(entry, f"robots[{k}]") for k, entry in enumerate(entries))
        robot = team[0].spec
    else:
        robot = _robot(_table(data["robot"], "robot"), "robot")
    team_size = data.get("team_size")

    task_table = _table(data["task"], "task")
    _keys(task_table, "task", {"ltl"}, set())
    task = _string(task_table["ltl"], "task.ltl", MAX_TASK_LENGTH, single_line=False)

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
        prior_correlations=tuple(correlations),
        robots=team,
        team_size=team_size,
    )
    validate_scenario(scenario)
    return scenario




def _robot(robot_table: Mapping[str, Any], where: str) -> RobotSpec:
    _keys(robot_table, where, {"start", "radius", "v_max", "omega_max", "sensing_range"}, {"sigma0", "kappa"})
    if not isinstance(robot_table["start"], list):
        raise ScenarioError(
            f"{where}.start: expected a list of 3 numbers [x, y, heading], got {_show(robot_table['start'])}")
    try:
        return RobotSpec(
            start_pose=tuple(robot_table["start"]),
            radius=robot_table["radius"],
            v_max=robot_table["v_max"],
            omega_max=robot_table["omega_max"],
            sensing_range=robot_table["sensing_range"],
            sigma0=robot_table.get("sigma0", 0.01),
            kappa=robot_table.get("kappa", 0.05),
        )
    except ScenarioError as exc:
        if where == "robot":
            raise
        raise ScenarioError(str(exc).replace("robot.", f"{where}.", 1)) from exc


def _team_robot(entry: Any, where: str) -> TeamRobot:
    """One ``[[robots]]`` table: ``name`` and the keys of ``[robot]``."""
    table = dict(_table(entry, where))
    if "name" not in table:
        raise ScenarioError(f"{where}: missing required key(s) name")
    name = _string(table.pop("name"), f"{where}.name", MAX_NAME)
    return TeamRobot(name, _robot(table, where))


SCENARIO_PACKAGE = "rip_opt.world.scenarios"


def builtin_scenarios() -> dict[str, str]:
    """Names of the built-in scenarios with their one-line descriptions.

    Returns
    -------
    dict of str to str
        Name → description, sorted by name.
    """
    from importlib import resources  # on first use: it imports tempfile and shutil

    out = {}
    for entry in sorted(resources.files(SCENARIO_PACKAGE).iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            data = tomllib.loads(entry.read_text(encoding="utf-8"))
            out[entry.name[:-5]] = str(data.get("description", "")).strip().splitlines()[0:1][0] if data.get(
                "description") else ""
    return out


def loads_scenario(text: str, name: str = "scenario") -> Scenario:
    """Parse a scenario from TOML text.

    Parameters
    ----------
    text : str
        The TOML document.
    name : str
        The scenario's name when the document has no ``name`` key (and the prefix of TOML errors).

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        For invalid TOML and every invalid entry or exceeded limit (the message names the entry).
    """
    if not isinstance(text, str):
        raise ScenarioError(f"{name}: expected TOML text (str), got {type(text).__name__}")
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(f"{name}: {len(text)} characters of TOML, at most {MAX_FILE_BYTES} allowed")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{name}: not valid TOML: {exc}") from exc
    except (RecursionError, ValueError) as exc:  # arrays nested thousands deep, integers of >4300 digits
        raise ScenarioError(f"{name}: not valid TOML: {type(exc).__name__}: {_show(str(exc))}") from None
    return parse_scenario(data, default_name=name)


_BUILTIN_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


def _read_file(path: Path) -> str:
    regular_file(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(f"scenario file {_show(str(path))} has {size} bytes, at most {MAX_FILE_BYTES} allowed")
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"scenario file {_show(str(path))} cannot be read: {exc.strerror or exc}") from None
    try:
        return raw.decode("utf-8-sig")  # a byte-order mark, as some editors write, is dropped
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario file {_show(str(path))} is not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
                            f"position {exc.start}); save it as UTF-8 TOML") from None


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
        For an unknown name; a missing, unreadable, oversized or non-UTF-8 file; invalid TOML; and
        every invalid entry or exceeded limit (module docstring; the message names the entry).
    """
    if not isinstance(name_or_path, (str, Path)):
        raise ScenarioError(f"a scenario is a built-in name or a .toml path, got {type(name_or_path).__name__}")
    text = str(name_or_path)
    if not text.strip() or "\x00" in text:
        raise ScenarioError(f"a scenario is a built-in name or a .toml path, got {_show(text)}")
    path = Path(name_or_path)
    try:
        is_path = path.suffix == ".toml" or path.exists() or not _BUILTIN_NAME.fullmatch(text)
    except OSError:  # e.g. a name longer than the file system allows
        is_path = path.suffix == ".toml" or not _BUILTIN_NAME.fullmatch(text)
    if is_path:
        return loads_scenario(_read_file(path), name=path.stem[:MAX_SCENARIO_NAME] or "scenario")
    from importlib import resources

    resource = resources.files(SCENARIO_PACKAGE).joinpath(f"{text}.toml")
    if len(text) > MAX_SCENARIO_NAME or not resource.is_file():
        known = ", ".join(builtin_scenarios())
        raise ScenarioError(f"unknown scenario {_show(text)}: give a .toml path or one of: {known}")
    return loads_scenario(resource.read_text(encoding="utf-8"), name=text)
