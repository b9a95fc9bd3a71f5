"""Seeded worlds where a task is feasible by construction but easy to fail (issue 25): the soundness study's
hard families.

* ``doorway`` — two rooms joined by one door (0.85–1.0 m) that a movable object ``m2`` plugs; the task
  concerns ``m1`` beyond the door.  Feasible: move ``m2`` aside, go through.
* ``corridor`` — the same with a corridor (1.0–1.2 m wide, 2 m long) instead of a door, ``m2`` inside it.
* ``tiny_region`` — a region barely larger than the object (side ``2ρ + 0.04 … 2ρ + 0.1``), in the open.
* ``hidden_blocker`` — two rooms joined by one door (0.95–1.1 m) in which ``m2`` really stands while the
  prior puts it 2–3 m away (beyond its 3-σ disk): only the range scan finds it.  ``m1`` lies beyond the door
  (the informative waypoints cross it) or on the robot's side with ``l1`` beyond it (the carry crosses it).
  Feasible: move ``m2`` aside when the scan finds it in the way.
* ``near_limits`` — the ``front``-like room with a robot near the plausibility limits: ``v_max`` such that
  crossing the workspace takes 40–70 % of ``time_limit``, a small sensing range.

Every scenario passes the loader; the task is ``F(grasp(m1) & F release(m1, l1))``.  A run that does not
succeed is a *failure on a feasible task*, classified by its typed cause.
"""

from __future__ import annotations

import numpy as np

from rip_opt.world.scenario import Scenario, loads_scenario

HARD_FAMILIES = ("doorway", "corridor", "tiny_region", "near_limits", "hidden_blocker")
TASK = "F(grasp(m1) & F release(m1, l1))"

_ROBOT = """[robot]
start = [1.0, 1.2, 0.0]
radius = 0.25
v_max = {v_max}
omega_max = 1.5
sensing_range = {sensing}
[task]
ltl = "{task}"
[mission]
time_limit = {limit}
"""


def _two_rooms(rng: np.random.Generator, corridor: bool) -> str:
    width = float(rng.uniform(1.0, 1.2) if corridor else rng.uniform(0.85, 1.0))
    y0 = float(rng.uniform(1.6, 2.6))
    x0, x1 = (3.0, 5.0) if corridor else (3.9, 4.1)
    m2 = ((x0 + x1) / 2 + float(rng.uniform(-0.2, 0.2)) * (x1 - x0) / 2, y0 + width / 2)
    m1 = (float(rng.uniform(6.0, 7.2)), float(rng.uniform(1.0, 4.0)))
    shift = rng.normal(0.0, 0.15, 2)
    return f"""name = "{'corridor' if corridor else 'doorway'}"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 5.0], [0.0, 5.0]]
[[workspace.obstacles]]
name = "south"
vertices = [[{x0}, 0.0], [{x1}, 0.0], [{x1}, {y0}], [{x0}, {y0}]]
[[workspace.obstacles]]
name = "north"
vertices = [[{x0}, {y0 + width}], [{x1}, {y0 + width}], [{x1}, 5.0], [{x0}, 5.0]]
[[regions]]
name = "l1"
vertices = [[0.4, 3.6], [1.6, 3.6], [1.6, 4.6], [0.4, 4.6]]
[[objects]]
name = "m1"
radius = 0.2
position = [{m1[0] + shift[0]}, {m1[1] + shift[1]}]
prior_mean = [{m1[0]}, {m1[1]}]
prior_cov = [[0.1, 0.0], [0.0, 0.1]]
[[objects]]
name = "m2"
radius = 0.2
position = [{m2[0]}, {m2[1]}]
prior_mean = [{m2[0]}, {m2[1]}]
prior_cov = [[0.0004, 0.0], [0.0, 0.0004]]
""" + _ROBOT.format(v_max=0.5, sensing=2.5, task=TASK, limit=900.0)


def _tiny_region(rng: np.random.Generator) -> str:
    rho = float(rng.uniform(0.08, 0.15))
    side = 2 * rho + float(rng.uniform(0.04, 0.1))
    cx, cy = float(rng.uniform(1.5, 4.5)), float(rng.uniform(2.5, 4.0))
    m1 = (float(rng.uniform(3.0, 5.2)), float(rng.uniform(0.8, 1.8)))
    h = side / 2
    return f"""name = "tiny_region"
[workspace]
boundary = [[0.0, 0.0], [6.0, 0.0], [6.0, 5.0], [0.0, 5.0]]
[[regions]]
name = "l1"
vertices = [[{cx - h}, {cy - h}], [{cx + h}, {cy - h}], [{cx + h}, {cy + h}], [{cx - h}, {cy + h}]]
[[objects]]
name = "m1"
radius = {rho}
position = [{m1[0]}, {m1[1]}]
prior_mean = [{m1[0] + float(rng.normal(0, 0.1))}, {m1[1] + float(rng.normal(0, 0.1))}]
prior_cov = [[0.05, 0.0], [0.0, 0.05]]
""" + _ROBOT.format(v_max=0.5, sensing=2.5, task=TASK, limit=600.0)


def _near_limits(rng: np.random.Generator) -> str:
    limit = 600.0
    diagonal = float(np.hypot(8.0, 6.0))
    fraction = float(rng.uniform(0.4, 0.7))
    v_max = diagonal / (fraction * limit)
    m1 = (float(rng.uniform(5.0, 7.0)), float(rng.uniform(3.0, 5.0)))
    return f"""name = "near_limits"
[workspace]
boundary = [[0.0, 0.0], [8.0, 0.0], [8.0, 6.0], [0.0, 6.0]]
[[regions]]
name = "l1"
vertices = [[0.5, 4.5], [1.7, 4.5], [1.7, 5.5], [0.5, 5.5]]
[[objects]]
name = "m1"
radius = 0.2
position = [{m1[0]}, {m1[1]}]
prior_mean = [{m1[0] + float(rng.normal(0, 0.1))}, {m1[1] + float(rng.normal(0, 0.1))}]
prior_cov = [[0.05, 0.0], [0.0, 0.05]]
[mission]
dt = 0.05
""".replace("[mission]\ndt = 0.05\n", "") + _ROBOT.format(v_max=round(v_max, 6),
                                                           sensing=round(float(rng.uniform(1.0, 1.5)), 3),
                                                           task=TASK, limit=limit)


def _hidden_blocker(rng: np.random.Generator) -> str:
    width = float(rng.uniform(0.95, 1.1))
    y0 = float(rng.uniform(1.8, 3.0))
    m2 = (5.0 + float(rng.uniform(-0.05, 0.05)), y0 + width / 2)
    angle = float(rng.uniform(0.5, 2.6))  # the prior 2–3 m up or down the robot's side of the wall
    distance = float(rng.uniform(2.0, 3.0))
    prior = (float(np.clip(m2[0] - 0.8 - abs(distance * np.cos(angle)) * 0.5, 0.8, 4.2)),
             float(np.clip(m2[1] + distance * np.sin(angle) * (1 if rng.random() < 0.5 else -1), 0.6, 5.4)))
    far_object = bool(rng.random() < 0.5)
    near, far = (float(rng.uniform(2.0, 3.5)), float(rng.uniform(1.5, 4.5))), \
        (float(rng.uniform(7.0, 8.8)), float(rng.uniform(1.5, 4.5)))
    m1, region = (far, (0.9, 4.4)) if far_object else (near, (8.8, 4.2))
    rx, ry = region
    return f"""name = "hidden_blocker"
[workspace]
boundary = [[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]]
[[workspace.obstacles]]
name = "south"
vertices = [[4.75, 0.0], [5.25, 0.0], [5.25, {y0}], [4.75, {y0}]]
[[workspace.obstacles]]
name = "north"
vertices = [[4.75, {y0 + width}], [5.25, {y0 + width}], [5.25, 6.0], [4.75, 6.0]]
[[regions]]
name = "l1"
vertices = [[{rx - 0.6}, {ry - 0.6}], [{rx + 0.6}, {ry - 0.6}], [{rx + 0.6}, {ry + 0.6}], [{rx - 0.6}, {ry + 0.6}]]
[[objects]]
name = "m1"
radius = 0.2
position = [{m1[0]}, {m1[1]}]
prior_mean = [{m1[0] + float(rng.normal(0, 0.1))}, {m1[1] + float(rng.normal(0, 0.1))}]
prior_cov = [[0.1, 0.0], [0.0, 0.1]]
[[objects]]
name = "m2"
radius = 0.2
position = [{m2[0]}, {m2[1]}]
prior_mean = [{prior[0]}, {prior[1]}]
prior_cov = [[0.2, 0.0], [0.0, 0.2]]
""" + _ROBOT.format(v_max=0.5, sensing=2.5, task=TASK, limit=900.0)


def hard_mission(family: str, seed: int) -> Scenario:
    """The seeded scenario of a hard family (module docstring); its task is feasible by construction."""
    rng = np.random.default_rng([seed, HARD_FAMILIES.index(family)])
    if family in ("doorway", "corridor"):
        text = _two_rooms(rng, corridor=family == "corridor")
    elif family == "tiny_region":
        text = _tiny_region(rng)
    elif family == "hidden_blocker":
        text = _hidden_blocker(rng)
    else:
        text = _near_limits(rng)
    return loads_scenario(text, name=f"{family}-{seed}")
