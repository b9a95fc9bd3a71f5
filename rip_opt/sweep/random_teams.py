"""Seeded random team missions: a small room, a few objects, two or three robots and a random team task.

Used by the team soundness tests and ``benchmarks/bench_teams.py`` (docs/concepts/teams.md#soundness).
The room is ``8 x 6`` m with two regions ``A`` and ``B`` in opposite corners and up to two unknown circular
obstacles; two or three objects (radius 0.15 m) lie in its middle band, each prior mean off the truth by a
draw of its prior; the robots start on the west and east walls.  The task is drawn from templates mixing
plain and robot-qualified atoms: deliveries, a delivery by a named robot, an ordering that forces two
releases apart, a pick-up by one robot and delivery by any, an avoidance.  Every draw is rejected until the
scenario loader accepts it (:func:`rip_opt.world.parse_scenario`); the same seed gives the same mission.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rip_opt.errors import ScenarioError
from rip_opt.world import Scenario, parse_scenario

#: The task templates (``{o1}``, ``{o2}``, ``{o3}`` objects, ``{r}`` a robot).
TEAM_TASKS = (
    "F release({o1}, A) & F release({o2}, B)",
    "F release({o1}, A)@{r} & F release({o2}, A)",
    "(!release({o2}, B) U release({o1}, A)) & F release({o2}, B)",
    "F(grasp({o1})@{r} & F release({o1}, B)) & F release({o2}, A)",
    "G !grasp({o3}) & F release({o1}, B)",
    "F release({o1}, B) & F release({o2}, B) & F release({o3}, A)",
)

_ROOM = (8.0, 6.0)
_REGIONS = {"A": [[0.4, 0.4], [1.6, 0.4], [1.6, 1.6], [0.4, 1.6]],
            "B": [[6.4, 4.4], [7.6, 4.4], [7.6, 5.6], [6.4, 5.6]]}


def _document(rng: np.random.Generator, n_robots: int) -> dict[str, Any]:
    width, height = _ROOM
    n_objects = int(rng.integers(2, 4))
    objects: list[dict[str, Any]] = []
    while len(objects) < n_objects:
        p = np.array([rng.uniform(2.4, 5.6), rng.uniform(0.8, 5.2)])
        if all(np.linalg.norm(p - np.array(o["position"])) > 0.9 for o in objects):
            sigma = 0.15
            mean = p + rng.normal(0.0, sigma, 2)
            objects.append({"name": f"m{len(objects) + 1}", "radius": 0.15, "position": [float(p[0]), float(p[1])],
                            "prior_mean": [float(mean[0]), float(mean[1])],
                            "prior_cov": [[sigma**2, 0.0], [0.0, sigma**2]]})
    unknown = []
    for k in range(int(rng.integers(0, 3))):
        c = [float(rng.uniform(2.2, 5.8)), float(rng.uniform(1.0, 5.0))]
        unknown.append({"name": f"rock{k + 1}", "type": "circle", "center": c, "radius": float(rng.uniform(0.2, 0.4))})
    starts = [[0.7, float(rng.uniform(2.4, 4.2)), 0.0], [7.3, float(rng.uniform(1.4, 3.4)), math.pi],
              [4.0, 0.6, math.pi / 2]][:n_robots]
    robots = [{"name": f"r{k + 1}", "start": s, "radius": 0.25, "v_max": 0.6, "omega_max": 1.5,
               "sensing_range": 2.5} for k, s in enumerate(starts)]
    names = [o["name"] for o in objects]
    template = TEAM_TASKS[int(rng.integers(len(TEAM_TASKS)))]
    while "{o3}" in template and len(names) < 3:
        template = TEAM_TASKS[int(rng.integers(len(TEAM_TASKS)))]
    order = [names[int(i)] for i in rng.permutation(len(names))]
    task = template.format(o1=order[0], o2=order[1], o3=order[2] if len(order) > 2 else order[1],
                           r=f"r{int(rng.integers(n_robots)) + 1}")
    return {"name": "random_team", "workspace": {"boundary": [[0.0, 0.0], [width, 0.0], [width, height],
                                                               [0.0, height]]},
            "regions": [{"name": n, "vertices": v} for n, v in _REGIONS.items()], "objects": objects,
            "unknown_obstacles": unknown, "robots": robots, "mission": {"time_limit": 400.0},
            "task": {"ltl": task}}


def random_team_scenario(seed: int, n_robots: int | None = None) -> Scenario:
    """The random team mission of ``seed`` (module docstring); ``n_robots`` 2 or 3 (default: drawn).

    Parameters
    ----------
    seed : int
        The seed; the same seed gives the same scenario.
    n_robots : int, optional
        The team's size, 2 or 3.

    Returns
    -------
    Scenario
        A validated scenario with ``[[robots]]``.
    """
    rng = np.random.default_rng([seed, 27])
    size = int(rng.integers(2, 4)) if n_robots is None else int(n_robots)
    for _ in range(200):
        try:
            return parse_scenario(_document(rng, size), default_name="random_team")
        except ScenarioError:
            continue
    raise ScenarioError(f"no valid random team scenario for seed {seed} after 200 draws")
