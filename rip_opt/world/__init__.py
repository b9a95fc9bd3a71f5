"""The shared world model: workspace, obstacles, regions, movable objects, scenarios (docs/concepts/models.md#workspace,
docs/concepts/missions.md#scenarios)."""

from rip_opt.world.geometry import SightChecker, line_of_sight, signed_distance, signed_distances
from rip_opt.world.scenario import (
    RobotSpec,
    Scenario,
    builtin_scenarios,
    load_scenario,
    loads_scenario,
    parse_scenario,
)
from rip_opt.world.shapes import (
    CircleObstacle,
    EllipseObstacle,
    MovableObject,
    Obstacle,
    PolygonObstacle,
    Region,
)
from rip_opt.world.workspace import FreeSpace, Workspace

__all__ = [
    "CircleObstacle",
    "EllipseObstacle",
    "FreeSpace",
    "MovableObject",
    "Obstacle",
    "PolygonObstacle",
    "Region",
    "RobotSpec",
    "Scenario",
    "SightChecker",
    "Workspace",
    "builtin_scenarios",
    "line_of_sight",
    "load_scenario",
    "loads_scenario",
    "parse_scenario",
    "signed_distance",
    "signed_distances",
]
