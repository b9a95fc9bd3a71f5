"""Semantic checks of a whole scenario: priors positive definite, sizes within the limits, everything
inside the workspace and in free space, regions apart, names usable in a task (:func:`validate_scenario`)."""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np
from shapely.geometry import Point

from rip_opt.errors import ParameterError, ScenarioError
from rip_opt.params.mission import check_step_bound
from rip_opt.world.fitting import release_room
from rip_opt.world.scenario_model import (
    MAX_COORDINATE,
    MAX_OBJECTS,
    MAX_OBSTACLES,
    MAX_REGIONS,
    MAX_SCENARIO_NAME,
    MAX_TASK_LENGTH,
    MAX_TOTAL_VERTICES,
    MAX_VARIANCE,
    MAX_WORKSPACE_SIZE,
    MIN_VARIANCE,
    RobotSpec,
    Scenario,
    _show,
)
from rip_opt.world.shapes import (
    MovableObject,
)

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass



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
    _check_plausible_robot(scenario)
    try:
        check_step_bound(scenario.mission, scenario.robot.radius, scenario.robot.v_max)
    except ParameterError as exc:
        raise ScenarioError(f"mission.dt: {exc}") from exc
    for k, member in enumerate(scenario.robots):
        _check_plausible_robot(scenario, member.spec, f"robots[{k}]")
        try:
            check_step_bound(scenario.mission, member.spec.radius, member.spec.v_max)
        except ParameterError as exc:
            raise ScenarioError(f"mission.dt (robots[{k}]): {exc}") from exc


MIN_SIZE = 1e-3
"""Smallest robot radius, object radius and sensing range accepted (m): below a millimetre nothing here is
physical, and the planners' grids and tolerances stop meaning anything."""
CONTACT = 1e-9
"""Clearance (m) at or below which two shapes touch: an object must keep more than this from the boundary,
every obstacle and every other object at the start (the world's collision check counts ``−CONTACT`` as
contact, the loader refuses contact itself)."""


def _check_plausible_robot(scenario: Scenario, robot: RobotSpec | None = None, label: str = "robot") -> None:
    """The robot must be able to do something within its mission: radii and sensing range of at least
    :data:`MIN_SIZE`, and crossing the workspace — its bounding box's diagonal at ``v_max``, plus a half turn
    at ``omega_max`` — must fit in ``time_limit``."""
    robot = scenario.robot if robot is None else robot
    for name in ("radius", "sensing_range"):
        value = getattr(robot, name)
        if value < MIN_SIZE:
            raise ScenarioError(f"{label}.{name} = {value:g} m is below the smallest accepted, {MIN_SIZE:g} m")
    for k, obj in enumerate(scenario.objects):
        if obj.radius < MIN_SIZE:
            raise ScenarioError(f"objects[{k}] ({obj.name!r}): radius {obj.radius:g} m is below the smallest "
                                f"accepted, {MIN_SIZE:g} m")
    xmin, ymin, xmax, ymax = scenario.workspace.bounds
    diagonal = math.hypot(xmax - xmin, ymax - ymin)
    crossing = diagonal / robot.v_max + math.pi / robot.omega_max
    limit = scenario.mission.time_limit
    if crossing > limit:
        raise ScenarioError(
            f"{label}: crossing the workspace once takes at least {crossing:.3g} s (its {diagonal:.3g} m diagonal at "
            f"v_max = {robot.v_max:g} m/s plus a half turn at omega_max = {robot.omega_max:g} rad/s), more than the "
            f"mission's time_limit of {limit:g} s; raise v_max or omega_max, or [mission] time_limit")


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
        # one rule for touching (CONTACT): against the boundary, the obstacles and the other objects alike
        centre = Point(*obj.true_position)
        if not outline.contains(centre) or outline.exterior.distance(centre) - obj.radius <= CONTACT:
            raise ScenarioError(
                f"objects[{k}] ({obj.name!r}): the object at {obj.true_position} is not strictly inside the "
                "workspace (it touches or crosses the boundary)")
        for obstacle in obstacles:
            if obstacle.geometry.distance(centre) - obj.radius <= CONTACT:
                raise ScenarioError(
                    f"objects[{k}] ({obj.name!r}): the object at {obj.true_position} touches or overlaps obstacle "
                    f"{obstacle.name!r}; move it into free space")
        for other in scenario.objects[:k]:
            if centre.distance(Point(*other.true_position)) - obj.radius - other.radius <= CONTACT:
                raise ScenarioError(f"objects[{k}] ({obj.name!r}) touches or overlaps object {other.name!r}; "
                                    "separate them")
        _check_prior_mean(scenario, k, obj)
        reach = scenario.robot.radius + obj.radius
        if scenario.robot.sensing_range <= reach:
            raise ScenarioError(
                f"robot.sensing_range ({scenario.robot.sensing_range} m) is not longer than the grasp distance of "
                f"objects[{k}] ({obj.name!r}): robot radius + object radius = {reach:g} m, so the camera could "
                "never see it from where the gripper can take it; increase sensing_range")
    _check_correlations(scenario)
    members = [(scenario.robot, "robot")] if not scenario.robots else [
        (m.spec, f"robots[{k}]") for k, m in enumerate(scenario.robots)]
    for spec, label in members:
        _check_start(scenario, spec, label, outline, obstacles)
    _check_team(scenario)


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
    """Regions must not overlap (a put-down is one letter ``{release(o, r)}`` with one region,
    docs/concepts/symbolic-controller.md#letters-and-feasible-edges)
    and each must hold a usable release spot for the smallest object (:func:`rip_opt.world.fitting.release_room`:
    its disk free and a free stance of the robot at ``r + ρ`` from it), the test the release uses."""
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
    r = scenario.robot.radius
    for k, region in enumerate(regions):
        room = release_room(scenario.workspace, region.geometry, r, rho)
        if room.is_empty or room.area <= 0.0:
            raise ScenarioError(
                f"regions[{k}] ({region.name!r}): no object can be released inside it: no spot of it keeps the "
                f"smallest object (radius {rho:g} m) off the known obstacles and the boundary with a free stance "
                f"for the robot (radius {r:g} m) at {r + rho:g} m from it; move or enlarge the region")


def _check_start(scenario: Scenario, robot: RobotSpec, label: str, outline: Any, obstacles: Any) -> None:
    """A robot's start disk lies strictly inside the workspace, off every obstacle and object."""
    x, y, _ = robot.start_pose
    robot_disk = Point(x, y).buffer(robot.radius)
    if not outline.contains(robot_disk) or outline.exterior.distance(Point(x, y)) <= robot.radius:
        raise ScenarioError(f"{label}.start: the robot disk at ({x}, {y}) (radius {robot.radius}) is not "
                            "strictly inside the workspace; move the start away from the boundary")
    for obstacle in obstacles:
        if robot_disk.intersects(obstacle.geometry):
            raise ScenarioError(f"{label}.start: the robot at ({x}, {y}) overlaps obstacle {obstacle.name!r}")
    for obj in scenario.objects:
        if robot_disk.intersects(obj.geometry):
            raise ScenarioError(f"{label}.start: the robot at ({x}, {y}) overlaps object {obj.name!r}")


def _check_team(scenario: Scenario) -> None:
    """A team's robots have unique identifier names and start apart; ``team_size`` counts some of them;
    ``robot`` is the first team robot's spec (docs/concepts/teams.md#scenarios)."""
    robots = scenario.robots
    if not robots:
        if scenario.team_size not in (None, 1):
            raise ScenarioError(f"team_size: a scenario with one [robot] runs a team of one, got {scenario.team_size}")
        return
    if scenario.robot != robots[0].spec:
        raise ScenarioError("robot: with [[robots]], the robot is the first team robot's spec")
    seen: set[str] = set()
    for k, member in enumerate(robots):
        name = member.name
        if not isinstance(name, str) or not (name[:1].isalpha() or name[:1] == "_") or not all(
                c.isalnum() or c == "_" for c in name) or name in LTL_KEYWORDS or set(name) <= {"X", "F", "G"}:
            raise ScenarioError(f"robots[{k}].name: {_show(name)} is not usable in a task formula (grasp(o)@name); "
                                "use letters, digits and '_', starting with a letter (e.g. 'r1')")
        if name in seen:
            raise ScenarioError(f"robots[{k}].name: duplicate robot name {name!r}")
        seen.add(name)
        x, y, _ = member.spec.start_pose
        for j, other in enumerate(robots[:k]):
            ox, oy, _ = other.spec.start_pose
            if math.hypot(x - ox, y - oy) <= member.spec.radius + other.spec.radius + CONTACT:
                raise ScenarioError(f"robots[{k}].start: robot {name!r} overlaps robot {other.name!r} "
                                    f"(robots[{j}]) at the start; separate them")
    size = scenario.team_size
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= len(robots)):
        raise ScenarioError(f"team_size: expected an integer from 1 to {len(robots)} (the robots listed), "
                            f"got {_show(size)}")
