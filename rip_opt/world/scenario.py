"""Scenarios: the whole problem instance, loaded from TOML with strict validation (DESIGN §9).

A scenario file has the tables ``[workspace]`` (``boundary``, ``[[workspace.obstacles]]`` = the known
map), ``[[unknown_obstacles]]`` (truth only), ``[[regions]]``, ``[[objects]]``, ``[robot]``,
``[task]``, the optional ``[[prior_correlations]]`` (cross-covariances between objects' priors,
:class:`PriorCorrelation`) and the optional parameter tables ``[planner]``, ``[refine]``,
``[controller]`` and ``[mission]``.  Every error names the entry at fault, e.g. ``objects[0].prior_cov``, and is a
:class:`~rip_opt.errors.ScenarioError`; nothing else escapes :func:`load_scenario`.

Limits.  Sizes and magnitudes are bounded so that a mistyped or hostile file is refused with a
message instead of overflowing, hanging a solver or a figure:

==========================================  ====================================================
quantity                                    limit
==========================================  ====================================================
file size                                   ``MAX_FILE_BYTES`` = 2,000,000 bytes, UTF-8 text
every coordinate ``|x|``, ``|y|``           ``MAX_COORDINATE`` = 1,000 m
workspace bounding box, each side           ``MAX_WORKSPACE_SIZE`` = 100 m
any other number (radius, range, angle …)   ``MAX_MAGNITUDE`` = 1e6 in magnitude
prior covariance eigenvalues                ``MIN_VARIANCE`` = 1e-12 m² … ``MAX_VARIANCE`` = 1e4 m²
vertices of one polygon                     ``MAX_VERTICES`` = 1,000
vertices of all polygons together           ``MAX_TOTAL_VERTICES`` = 5,000
known obstacles / unknown obstacles         ``MAX_OBSTACLES`` = 100 each
objects / regions                           ``MAX_OBJECTS`` = 20 / ``MAX_REGIONS`` = 50
scenario name                               ``MAX_SCENARIO_NAME`` = 100 characters
names of obstacles, regions and objects     ``MAX_NAME`` = 64 characters
description                                 ``MAX_DESCRIPTION`` = 10,000 characters
task formula ``task.ltl``                   ``MAX_TASK_LENGTH`` = 10,000 characters (the symbolic
                                            controller then bounds its size and nesting)
integration step ``mission.dt``             ``dt ≤ DT_FRACTION · radius / v_max`` (a quarter of the
                                            radius per step) and ``time_limit / dt ≤ MAX_STEPS`` =
                                            2,000,000 steps (:mod:`rip_opt.params.mission`)
==========================================  ====================================================

Known and unknown obstacles must overlap the workspace (one lying entirely outside is a typo), objects
and the robot's start disk must lie inside it and in free space.  Regions must not overlap (one release
letter per put-down, DESIGN §4) and each must hold a free placement of the smallest object; object and
region names must be identifiers of the task syntax and not LTL keywords (``F``, ``G``, ``true``, ...).
Numbers are plain floats in every message.
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import Point

from rip_opt.errors import GeometryError, ParameterError, ScenarioError
from rip_opt.params import from_table
from rip_opt.params.controller import ControllerParams
from rip_opt.params.mission import MissionParams, check_step_bound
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

#: Largest scenario file read (bytes).
MAX_FILE_BYTES = 2_000_000
#: Largest ``|x|`` or ``|y|`` of any point (m).
MAX_COORDINATE = 1_000.0
#: Largest side of the workspace's bounding box (m).
MAX_WORKSPACE_SIZE = 100.0
#: Largest magnitude of any other number of a scenario.
MAX_MAGNITUDE = 1e6
#: Smallest and largest eigenvalue of a prior covariance (m²).
MIN_VARIANCE = 1e-12
MAX_VARIANCE = 1e4
#: Most vertices in one polygon, and in all polygons of a scenario together.
MAX_VERTICES = 1_000
MAX_TOTAL_VERTICES = 5_000
#: Most known obstacles, and most unknown obstacles.
MAX_OBSTACLES = 100
#: Most movable objects; most regions.
MAX_OBJECTS = 20
MAX_REGIONS = 50
#: Longest scenario name; longest name of an obstacle, region or object; longest description (characters).
MAX_SCENARIO_NAME = 100
MAX_NAME = 64
MAX_DESCRIPTION = 10_000
#: Longest task formula (characters).
MAX_TASK_LENGTH = 10_000


@dataclass(frozen=True)
class RobotSpec:
    """The robot: start pose ``(x, y, ψ)``, disk radius, input limits and camera parameters.

    Every field is checked on construction (also through :func:`dataclasses.replace`): numbers must be
    real and finite, ``|value| ≤`` :data:`MAX_MAGNITUDE` (coordinates ``≤`` :data:`MAX_COORDINATE`),
    all but ``kappa`` positive; they are stored as plain floats.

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
        For values that are not real numbers, not finite, too large, or not positive (``kappa``:
        negative).
    """

    start_pose: tuple[float, float, float]
    radius: float
    v_max: float
    omega_max: float
    sensing_range: float
    sigma0: float = 0.01
    kappa: float = 0.05

    def __post_init__(self) -> None:
        pose = self.start_pose
        if isinstance(pose, (str, bytes)) or not isinstance(pose, (list, tuple, np.ndarray)) or len(pose) != 3:
            raise ScenarioError(f"robot.start: expected a list of 3 numbers [x, y, heading], got {_show(pose)}")
        x, y, heading = (_number(v, f"robot.start[{k}]") for k, v in enumerate(pose))
        _coordinate(x, "robot.start[0]")
        _coordinate(y, "robot.start[1]")
        object.__setattr__(self, "start_pose", (x, y, heading))
        for name in ("radius", "v_max", "omega_max", "sensing_range", "sigma0"):
            object.__setattr__(self, name, _number(getattr(self, name), f"robot.{name}", positive=True))
        kappa = _number(self.kappa, "robot.kappa")
        if kappa < 0:
            raise ScenarioError(f"robot.kappa: must be non-negative, got {kappa}")
        object.__setattr__(self, "kappa", kappa)


@dataclass(frozen=True)
class PriorCorrelation:
    """The cross-covariance ``Σ_ab = E[(p_a − μ_a)(p_b − μ_b)ᵀ]`` (2×2, m²) of two objects' prior positions.

    ``[[prior_correlations]]`` in a scenario file (``objects = ["a", "b"]``, ``cov = [[…], […]]``).  The
    joint prior is then ``Σ0 = [Σ_jk]`` with the objects' own ``prior_cov`` on the diagonal blocks, these
    blocks off it (``Σ_ba = Σ_abᵀ``) and zero elsewhere; it must be positive definite.  A correlated
    prior is what lets a reading of one object inform another (DESIGN §5: the Riccati map is joint).
    """

    objects: tuple[str, str]
    cov: tuple[tuple[float, float], tuple[float, float]]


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
    prior_correlations : tuple of PriorCorrelation
        Cross-covariances between objects' priors (default none: independent priors).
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
    prior_correlations: tuple[PriorCorrelation, ...] = ()

    def prior_covariance(self) -> np.ndarray:
        """The joint prior covariance ``Σ0`` ``(2N, 2N)`` of the objects (:class:`PriorCorrelation`)."""
        n = len(self.objects)
        cov = np.zeros((2 * n, 2 * n))
        index = {o.name: j for j, o in enumerate(self.objects)}
        for j, obj in enumerate(self.objects):
            cov[2 * j:2 * j + 2, 2 * j:2 * j + 2] = np.asarray(obj.prior_cov, dtype=float)
        for corr in self.prior_correlations:
            a, b = index[corr.objects[0]], index[corr.objects[1]]
            block = np.asarray(corr.cov, dtype=float)
            cov[2 * a:2 * a + 2, 2 * b:2 * b + 2] = block
            cov[2 * b:2 * b + 2, 2 * a:2 * a + 2] = block.T
        return cov

    @property
    def planning_radius(self) -> float:
        """The disk the planner keeps clear, ``r_plan = r + field_margin``: the robot's radius grown by the
        reactive field's margin (:attr:`ControllerParams.field_margin`), so the field can reach every
        waypoint the planner returns."""
        return float(self.robot.radius + self.controller.field_margin)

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
             "planner", "refine", "controller", "mission", "prior_correlations"}
_TOP_REQUIRED = {"workspace", "objects", "robot", "task"}


def _show(value: Any, limit: int = 80) -> str:
    """A short plain rendering of a value for an error message (numpy scalars as plain numbers)."""
    if isinstance(value, np.generic):
        value = value.item()
    return _clip(repr(value), limit)


def _clip(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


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


def _number(value: Any, where: str, positive: bool = False, limit: float = MAX_MAGNITUDE) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ScenarioError(f"{where}: expected a number, got {_show(value)}")
    try:
        out = float(value)
    except OverflowError:
        raise ScenarioError(f"{where}: {len(str(abs(int(value))))}-digit integer is too large "
                            f"(at most {limit:g} in magnitude)") from None
    if not math.isfinite(out):
        raise ScenarioError(f"{where}: must be finite, got {_show(value)}")
    if abs(out) > limit:
        raise ScenarioError(f"{where}: {out:g} is too large (at most {limit:g} in magnitude)")
    if positive and out <= 0:
        raise ScenarioError(f"{where}: must be positive, got {out}")
    return out


def _coordinate(value: float, where: str) -> float:
    if abs(value) > MAX_COORDINATE:
        raise ScenarioError(
            f"{where}: coordinate {value:g} is too large (at most {MAX_COORDINATE:g} m from the origin)")
    return value


def _vector(value: Any, where: str, length: int, coordinates: bool = False) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != length:
        raise ScenarioError(f"{where}: expected a list of {length} numbers, got {_show(value)}")
    out = tuple(_number(v, f"{where}[{k}]") for k, v in enumerate(value))
    if coordinates:
        for k, v in enumerate(out):
            _coordinate(v, f"{where}[{k}]")
    return out


def _points(value: Any, where: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < 3:
        raise ScenarioError(f"{where}: expected a list of at least 3 [x, y] points")
    if len(value) > MAX_VERTICES:
        raise ScenarioError(f"{where}: {len(value)} vertices, at most {MAX_VERTICES} allowed; simplify the polygon")
    return tuple(_vector(p, f"{where}[{k}]", 2, coordinates=True) for k, p in enumerate(value))  # type: ignore[misc]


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
                                  _vector(entry["center"], f"{where}.center", 2, coordinates=True),  # type: ignore[arg-type]
                                  _number(entry["radius"], f"{where}.radius", positive=True))
        if kind == "ellipse":
            _keys(entry, where, {"name", "center", "semi_axes"}, {"type", "angle"})
            return EllipseObstacle(_string(entry["name"], f"{where}.name"),
                                   _vector(entry["center"], f"{where}.center", 2, coordinates=True),  # type: ignore[arg-type]
                                   _vector(entry["semi_axes"], f"{where}.semi_axes", 2),  # type: ignore[arg-type]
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
    _keys(data, "scenario", _TOP_REQUIRED, _TOP_KEYS - _TOP_REQUIRED)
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
        cov_rows = tuple(_vector(row, f"{where}.prior_cov[{r}]", 2) for r, row in enumerate(cov))
        try:
            obj = MovableObject(
                _string(entry["name"], f"{where}.name"),
                _number(entry["radius"], f"{where}.radius", positive=True),
                _vector(entry["position"], f"{where}.position", 2, coordinates=True),  # type: ignore[arg-type]
                _vector(entry["prior_mean"], f"{where}.prior_mean", 2, coordinates=True),  # type: ignore[arg-type]
                cov_rows,  # type: ignore[arg-type]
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
        rows = tuple(_vector(row, f"{where}.cov[{r}]", 2) for r, row in enumerate(block))
        correlations.append(PriorCorrelation(names_pair, rows))  # type: ignore[arg-type]

    robot_table = _table(data["robot"], "robot")
    _keys(robot_table, "robot", {"start", "radius", "v_max", "omega_max", "sensing_range"}, {"sigma0", "kappa"})
    if not isinstance(robot_table["start"], list):
        raise ScenarioError(
            f"robot.start: expected a list of 3 numbers [x, y, heading], got {_show(robot_table['start'])}")
    robot = RobotSpec(
        start_pose=tuple(robot_table["start"]),
        radius=robot_table["radius"],
        v_max=robot_table["v_max"],
        omega_max=robot_table["omega_max"],
        sensing_range=robot_table["sensing_range"],
        sigma0=robot_table.get("sigma0", 0.01),
        kappa=robot_table.get("kappa", 0.05),
    )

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
    )
    validate_scenario(scenario)
    return scenario


def _check_spd(cov: tuple[tuple[float, float], tuple[float, float]], where: str) -> None:
    """Symmetric, eigenvalues in ``[MIN_VARIANCE, MAX_VARIANCE]`` (computed without forming the determinant)."""
    (a, b), (c, d) = ((float(v) for v in row) for row in cov)
    shown = f"[[{a:g}, {b:g}], [{c:g}, {d:g}]]"
    if abs(b - c) > 1e-12 * max(1.0, abs(b), abs(c)):
        raise ScenarioError(f"{where}: prior covariance must be symmetric, got off-diagonals {b:g} and {c:g}")
    # Eigenvalues of [[a, b], [b, d]]: m ± r with m = (a + d)/2, r = hypot((a − d)/2, b) (no overflow: |entries| ≤ 1e6).
    m, r = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    low, high = m - r, m + r
    if not low > 0:
        raise ScenarioError(f"{where}: prior covariance must be positive definite, got {shown} "
                            f"(smallest eigenvalue {low:g})")
    if low < MIN_VARIANCE or high > MAX_VARIANCE:
        raise ScenarioError(f"{where}: prior covariance {shown} has eigenvalues {low:g} and {high:g} m²; "
                            f"they must lie in [{MIN_VARIANCE:g}, {MAX_VARIANCE:g}] m²")


def _check_correlations(scenario: Scenario) -> None:
    """Known, distinct objects, each pair once, finite blocks, and a positive definite joint prior whose
    eigenvalues stay in ``[MIN_VARIANCE, MAX_VARIANCE]``."""
    known = set(scenario.object_names)
    seen: set[frozenset[str]] = set()
    for k, corr in enumerate(scenario.prior_correlations):
        where = f"prior_correlations[{k}]"
        a, b = corr.objects
        for name in (a, b):
            if name not in known:
                raise ScenarioError(f"{where}.objects: unknown object {name!r}; known objects: "
                                    f"{sorted(known)}")
        if a == b:
            raise ScenarioError(f"{where}.objects: an object's own covariance is its prior_cov; name two "
                                f"different objects, got {a!r} twice")
        if frozenset((a, b)) in seen:
            raise ScenarioError(f"{where}: the pair ({a!r}, {b!r}) is correlated twice; keep one entry")
        seen.add(frozenset((a, b)))
        block = np.asarray(corr.cov, dtype=float)
        if block.shape != (2, 2) or not np.all(np.isfinite(block)):
            raise ScenarioError(f"{where}.cov: expected a finite 2x2 matrix, got {_show(corr.cov)}")
    if not scenario.prior_correlations:
        return
    eig = np.linalg.eigvalsh(scenario.prior_covariance())
    if not eig[0] > 0:
        raise ScenarioError("prior_correlations: the joint prior covariance (the objects' prior_cov blocks with "
                            f"these cross-covariances) is not positive definite (smallest eigenvalue {eig[0]:g}); "
                            "weaken the correlations")
    if eig[0] < MIN_VARIANCE or eig[-1] > MAX_VARIANCE:
        raise ScenarioError(f"prior_correlations: the joint prior covariance has eigenvalues {eig[0]:g} … "
                            f"{eig[-1]:g} m²; they must lie in [{MIN_VARIANCE:g}, {MAX_VARIANCE:g}] m²")


def _polygon_vertices(scenario: Scenario) -> int:
    shapes = (*scenario.all_obstacles, *scenario.workspace.regions)
    return len(scenario.workspace.boundary) + sum(len(getattr(s, "vertices", ())) for s in shapes)


def _check_sizes(scenario: Scenario) -> None:
    """Counts, magnitudes and the integration step (module docstring, *Limits*)."""
    ws = scenario.workspace
    for label, count, limit in (("workspace.obstacles", len(ws.obstacles), MAX_OBSTACLES),
                                ("unknown_obstacles", len(scenario.unknown_obstacles), MAX_OBSTACLES),
                                ("regions", len(ws.regions), MAX_REGIONS),
                                ("objects", len(scenario.objects), MAX_OBJECTS)):
        if count > limit:
            raise ScenarioError(f"{label}: {count} entries, at most {limit} allowed")
    total = _polygon_vertices(scenario)
    if total > MAX_TOTAL_VERTICES:
        raise ScenarioError(f"the polygons have {total} vertices together, at most {MAX_TOTAL_VERTICES} allowed; "
                            "simplify them")
    if len(scenario.name) > MAX_SCENARIO_NAME or not scenario.name.strip():
        raise ScenarioError(f"name: must be 1 to {MAX_SCENARIO_NAME} characters, got {len(scenario.name)}")
    xmin, ymin, xmax, ymax = ws.bounds
    if max(abs(xmin), abs(ymin), abs(xmax), abs(ymax)) > MAX_COORDINATE:
        raise ScenarioError(f"workspace.boundary: coordinates must be at most {MAX_COORDINATE:g} m from the origin")
    if max(xmax - xmin, ymax - ymin) > MAX_WORKSPACE_SIZE:
        raise ScenarioError(f"workspace.boundary: the workspace is {xmax - xmin:g} m x {ymax - ymin:g} m; each side "
                            f"may be at most {MAX_WORKSPACE_SIZE:g} m")
    if len(scenario.task) > MAX_TASK_LENGTH:
        raise ScenarioError(f"task.ltl: {len(scenario.task)} characters, at most {MAX_TASK_LENGTH} allowed")
    try:
        check_step_bound(scenario.mission, scenario.robot.radius, scenario.robot.v_max)
    except ParameterError as exc:
        raise ScenarioError(f"mission.dt: {exc}") from exc


def _bounds_text(geometry: Any) -> str:
    xmin, ymin, xmax, ymax = (float(v) for v in geometry.bounds)
    return f"[{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}]"


def validate_scenario(scenario: Scenario) -> None:
    """Consistency checks across entries: limits, unique names, nothing starting inside an obstacle, etc.

    Parameters
    ----------
    scenario : Scenario
        The scenario to check (also one built in code or changed by overrides).

    Raises
    ------
    ScenarioError
        Naming the entry at fault: a limit of the module docstring exceeded, a duplicate name, an
        obstacle entirely outside the workspace, an object or the robot outside the workspace or
        overlapping an obstacle or another object, or an integration step too large for the robot.
    """
    if not isinstance(scenario, Scenario):
        raise ScenarioError(f"expected a Scenario, got {type(scenario).__name__}")
    _check_sizes(scenario)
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
    _check_task_names(scenario)
    _check_regions(scenario)
    obstacles = scenario.all_obstacles
    for label, group in (("workspace.obstacles", scenario.workspace.obstacles),
                         ("unknown_obstacles", scenario.unknown_obstacles)):
        for k, obstacle in enumerate(group):
            if not outline.intersection(obstacle.geometry).area > 0:
                raise ScenarioError(f"{label}[{k}] ({obstacle.name!r}) lies entirely outside the workspace "
                                    f"boundary {_bounds_text(outline)}; move it inside or remove it")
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
        _check_prior_mean(scenario, k, obj)
        reach = scenario.robot.radius + obj.radius
        if scenario.robot.sensing_range <= reach:
            raise ScenarioError(
                f"robot.sensing_range ({scenario.robot.sensing_range} m) is not longer than the grasp distance of "
                f"objects[{k}] ({obj.name!r}): robot radius + object radius = {reach:g} m, so the camera could "
                "never see it from where the gripper can take it; increase sensing_range")
    _check_correlations(scenario)
    x, y, _ = scenario.robot.start_pose
    robot_disk = Point(x, y).buffer(scenario.robot.radius)
    if not outline.contains(robot_disk) or outline.exterior.distance(Point(x, y)) <= scenario.robot.radius:
        raise ScenarioError(f"robot.start: the robot disk at ({x}, {y}) (radius {scenario.robot.radius}) is not "
                            "strictly inside the workspace; move the start away from the boundary")
    for obstacle in obstacles:
        if robot_disk.intersects(obstacle.geometry):
            raise ScenarioError(f"robot.start: the robot at ({x}, {y}) overlaps obstacle {obstacle.name!r}")
    for obj in scenario.objects:
        if robot_disk.intersects(obj.geometry):
            raise ScenarioError(f"robot.start: the robot at ({x}, {y}) overlaps object {obj.name!r}")


def _check_prior_mean(scenario: Scenario, k: int, obj: MovableObject) -> None:
    """The prior estimate must lie in the workspace and outside every known obstacle: the robot plans its
    approach and grasp circle around it before any reading (the true position may still differ)."""
    mean = Point(*obj.prior_mean)
    if not scenario.workspace.boundary_geometry.covers(mean):
        raise ScenarioError(f"objects[{k}] ({obj.name!r}): prior_mean {tuple(obj.prior_mean)} lies outside the "
                            "workspace; put the estimate inside it")
    for obstacle in scenario.workspace.obstacles:
        if obstacle.geometry.covers(mean):
            raise ScenarioError(
                f"objects[{k}] ({obj.name!r}): prior_mean {tuple(obj.prior_mean)} lies inside the known obstacle "
                f"{obstacle.name!r}; the robot plans around its estimate before any reading, so put the estimate "
                "in free space (the true position may still differ)")


LTL_KEYWORDS = frozenset({"true", "false", "X", "F", "G", "U", "R", "V", "grasp", "release"})
"""Words an object or region name cannot be: the task formula would read them as operators."""


def _check_task_names(scenario: Scenario) -> None:
    """Object and region names appear in the task's atoms, so each must be an identifier of the LTL
    syntax (a letter or ``_``, then letters, digits, ``_``) and not a keyword (nor a word of only
    ``X``/``F``/``G``, which the formula reads as stacked operators, e.g. ``GF``)."""
    groups = (("objects", [o.name for o in scenario.objects]),
              ("regions", [r.name for r in scenario.workspace.regions]))
    for label, names in groups:
        for k, name in enumerate(names):
            if not (name[:1].isalpha() or name[:1] == "_") or not all(c.isalnum() or c == "_" for c in name):
                raise ScenarioError(f"{label}[{k}]: name {_show(name)} is not usable in a task formula; use "
                                    f"letters, digits and '_' only, starting with a letter or '_' (e.g. 'm1')")
            if name in LTL_KEYWORDS or set(name) <= {"X", "F", "G"}:
                raise ScenarioError(f"{label}[{k}]: name {name!r} is an LTL keyword or operator; rename it "
                                    f"(e.g. '{name.lower()}1')")


def _check_regions(scenario: Scenario) -> None:
    """Regions must not overlap (a put-down is one letter ``{release(o, r)}`` with one region, DESIGN §4)
    and each must hold a free placement for the smallest object: a centre ``c`` in the region with
    ``B(c, ρ_min)`` inside the workspace and off every known obstacle."""
    regions = scenario.workspace.regions
    for k, region in enumerate(regions):
        for other in regions[:k]:
            if region.geometry.relate_pattern(other.geometry, "T********"):
                raise ScenarioError(
                    f"regions[{k}] ({region.name!r}) overlaps region {other.name!r}; a put-down must read as "
                    f"one release letter, so make them disjoint (shrink or move one; touching edges are fine)")
    if not scenario.objects:
        return
    rho = min(o.radius for o in scenario.objects)
    outline = scenario.workspace.boundary_geometry.buffer(-rho)
    blocked = [o.geometry.buffer(rho) for o in scenario.workspace.obstacles]
    for k, region in enumerate(regions):
        room = region.geometry.intersection(outline)
        for grown in blocked:
            if room.is_empty:
                break
            room = room.difference(grown)
        if room.is_empty or room.area <= 0.0:
            raise ScenarioError(
                f"regions[{k}] ({region.name!r}): no object fits inside it (every spot is within {rho:g} m of a "
                f"known obstacle or the boundary); move or enlarge the region")


# --------------------------------------------------------------------------- loading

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
    try:
        if not path.is_file():
            raise ScenarioError(f"scenario file {_show(str(path))} does not exist")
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
