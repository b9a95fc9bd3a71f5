"""Indoor worlds built in code: the two-room door world of the door sweep (docs/concepts/missions.md#scenarios).

:func:`door_world` is the 10 × 8 m world of two rooms joined by one door, used by the door-sweep
tests and the indoor benchmark.  The dividing wall is the strip ``x ∈ [4.9, 5.1]``; it touches the
boundary at ``y = 0`` and ``y = 8`` and is split by a door of width ``door`` centred at ``y = 4``
(two known obstacles, one per wall segment).  The robot starts in the near (left) room at
``(1, 1)``, the goal region ``l1`` is the 1.2 m square centred at ``(1.2, 6.6)`` in the same room,
the object ``m1`` (radius 0.2 m) lies in the far (right) room at ``(8.1, 6.1)`` with prior mean
``(7.8, 5.8)`` and covariance ``0.3 I`` (the ``front`` scenario's object), so the task
``F(grasp(m1) & F release(m1, l1))`` needs the door twice, the second time carrying the object.
With ``rooms = 1`` the wall is left out (the same world as one room); ``rooms = 3`` adds a second
wall at ``x ∈ [7.4, 7.6]`` (so the world's rooms are 5, 2.5 and 2.5 m wide) and moves the object to
the third room, which is what the planner benchmark's 1, 2, 3-room series uses.
"""

from __future__ import annotations

from typing import Any

from rip_opt.errors import ScenarioError
from rip_opt.world.scenario import Scenario, parse_scenario

#: Half the thickness of a dividing wall (m).
WALL_HALF = 0.1
#: Centre of every door along its wall (m).
DOOR_Y = 4.0


def _wall(x: float, door: float, name: str, height: float) -> list[dict[str, Any]]:
    low, high = DOOR_Y - door / 2.0, DOOR_Y + door / 2.0
    a, b = x - WALL_HALF, x + WALL_HALF
    return [
        {"name": f"{name}_south", "vertices": [[a, 0.0], [b, 0.0], [b, low], [a, low]]},
        {"name": f"{name}_north", "vertices": [[a, high], [b, high], [b, height], [a, height]]},
    ]


def door_world(door: float = 1.0, rooms: int = 2, robot_radius: float = 0.25, object_radius: float = 0.2,
               **tables: Any) -> Scenario:
    """The two-room door world (module docstring) as a validated :class:`Scenario`.

    Parameters
    ----------
    door : float
        Width of each door (m), in ``(0, 7)``.
    rooms : int
        1, 2 or 3 rooms in a row.
    robot_radius, object_radius : float
        Radii of the robot and of the object ``m1`` (m).
    **tables
        Optional parameter tables (``planner``, ``refine``, ``controller``, ``mission``) as mappings.

    Returns
    -------
    Scenario
        The scenario ``door_<width>cm`` (``rooms<k>_door_<width>cm`` when ``rooms != 2``).

    Raises
    ------
    ScenarioError
        For a door outside ``(0, 7)`` m, a room count other than 1, 2, 3, or an invalid table.
    """
    if not 0.0 < float(door) < 7.0:
        raise ScenarioError(f"door width must lie in (0, 7) m, got {float(door)}")
    if rooms not in (1, 2, 3):
        raise ScenarioError(f"rooms must be 1, 2 or 3, got {rooms!r}")
    width, height = 10.0, 8.0
    walls: list[dict[str, Any]] = []
    if rooms >= 2:
        walls += _wall(5.0, door, "wall", height)
    if rooms == 3:
        walls += _wall(7.5, door, "wall2", height)
    position, mean = ([8.1, 6.1], [7.8, 5.8]) if rooms < 3 else ([8.9, 6.1], [8.6, 5.8])
    name = f"door_{round(door * 100)}cm" if rooms == 2 else f"rooms{rooms}_door_{round(door * 100)}cm"
    data: dict[str, Any] = {
        "name": name,
        "description": f"{rooms} room(s) in a row joined by {door:g} m doors; carry m1 from the far room to l1.",
        "workspace": {"boundary": [[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]], "obstacles": walls},
        "regions": [{"name": "l1", "vertices": [[0.6, 6.0], [1.8, 6.0], [1.8, 7.2], [0.6, 7.2]]}],
        "objects": [{"name": "m1", "radius": object_radius, "position": position, "prior_mean": mean,
                     "prior_cov": [[0.3, 0.0], [0.0, 0.3]]}],
        "robot": {"start": [1.0, 1.0, 0.0], "radius": robot_radius, "v_max": 0.5, "omega_max": 1.5,
                  "sensing_range": 3.0},
        "task": {"ltl": "F(grasp(m1) & F release(m1, l1))"},
    }
    data.update(tables)
    return parse_scenario(data, default_name=name)
