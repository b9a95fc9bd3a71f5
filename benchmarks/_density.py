"""Seeded worlds of one density for the benchmark scripts (bench_control_period, bench_growth): the TOML text of
a mission in a :class:`~rip_opt.reactive.random_worlds.RandomWorld`, free poses drawn in it, and the
controller step timed at those poses with the map fixed.

Import it from a script in benchmarks/ after putting that folder on ``sys.path`` (as :mod:`_report`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.reactive import ReactiveController, SensedWorld
from rip_opt.reactive.random_worlds import RandomWorld

OBJECT_RADIUS = 0.2
"""Radius of every object of :func:`mission_scenario` (m)."""


def mission_scenario(world: RandomWorld, name: str, others: Sequence[tuple[np.ndarray, np.ndarray]] = (), *,
                     target: tuple[np.ndarray, np.ndarray] | None = None, all_known: bool = False) -> str:
    """The TOML text of a mission in ``world``: grasp ``m1``, release it in a 1 m square ``home`` around the start.

    Polygons 0, 2, 4, … (the wall first) are known, the others unknown familiar ones (at most 100 of each);
    with ``all_known`` every polygon is known (at most 100).  Objects have radius :data:`OBJECT_RADIUS` and
    prior covariance 0.1 I; ``target`` is ``(position, prior mean)`` of ``m1`` (default: at the world's goal,
    the prior mean 0.25 m off); ``others`` those of ``m2, m3, …``, in the world but not in the task.
    """
    known = [(k, g) for k, g in enumerate(world.familiar) if all_known or k % 2 == 0]
    unknown = [(k, g) for k, g in enumerate(world.familiar) if not all_known and k % 2 == 1]
    if max(len(known), len(unknown)) > 100:
        raise ValueError(f"a scenario holds at most 100 known and 100 unknown polygons, not {len(known)} and "
                         f"{len(unknown)}")

    def ring(g: Polygon) -> str:
        return "[" + ", ".join(f"[{x!r}, {y!r}]" for x, y in list(g.exterior.coords)[:-1]) + "]"

    size = float(world.workspace.bounds[2])
    lines = [f'name = "{name}"', "[workspace]", f"boundary = [[0.0, 0.0], [{size!r}, 0.0], [{size!r}, {size!r}], "
             f"[0.0, {size!r}]]"]
    for k, g in known:
        lines += ["[[workspace.obstacles]]", f'name = "known{k}"', f"vertices = {ring(g)}"]
    for k, g in unknown:
        lines += ["[[unknown_obstacles]]", f'name = "unknown{k}"', 'type = "polygon"', f"vertices = {ring(g)}"]
    sx, sy = world.start.tolist()
    lines += ["[[regions]]", 'name = "home"',
              f"vertices = [[{sx - 0.5!r}, {sy - 0.5!r}], [{sx + 0.5!r}, {sy - 0.5!r}], [{sx + 0.5!r}, {sy + 0.5!r}], "
              f"[{sx - 0.5!r}, {sy + 0.5!r}]]"]
    first = target if target is not None else (world.goal, world.goal + np.array([0.2, -0.15]))
    for k, (position, prior) in enumerate([first, *others], start=1):
        (px, py), (mx, my) = np.asarray(position, dtype=float).tolist(), np.asarray(prior, dtype=float).tolist()
        lines += ["[[objects]]", f'name = "m{k}"', f"radius = {OBJECT_RADIUS!r}", f"position = [{px!r}, {py!r}]",
                  f"prior_mean = [{mx!r}, {my!r}]", "prior_cov = [[0.1, 0.0], [0.0, 0.1]]"]
    lines += ["[robot]", f"start = [{sx!r}, {sy!r}, 0.0]", f"radius = {world.robot_radius!r}", "v_max = 0.5",
              "omega_max = 1.5", "sensing_range = 3.0",
              "[mission]", "time_limit = 3000.0",
              "[task]", 'ltl = "F(grasp(m1) & F release(m1, home))"']
    return "\n".join(lines) + "\n"


def free_poses(world: RandomWorld, body: float, count: int, rng: np.random.Generator,
               extra: Sequence[BaseGeometry] = ()) -> list[np.ndarray]:
    """``count`` poses ``(x, y, ψ)`` drawn uniformly whose position is more than ``body + 0.05`` from every
    obstacle of ``world`` and every geometry of ``extra``, and ``body + 0.1`` inside the boundary."""
    blocked = shapely.unary_union([*world.obstacles, *extra])
    size = float(world.workspace.bounds[2])
    out: list[np.ndarray] = []
    while len(out) < count:
        q = rng.uniform(body + 0.1, size - body - 0.1, 2)
        if blocked.distance(Point(q)) > body + 0.05:
            out.append(np.array([q[0], q[1], rng.uniform(-np.pi, np.pi)]))
    return out


def now() -> tuple[float, float]:
    """The wall clock and this thread's CPU time (s)."""
    return time.perf_counter(), time.thread_time()


def since(t0: tuple[float, float]) -> dict[str, float]:
    """``time_s`` (wall clock) and ``cpu_s`` (this thread's CPU time) since ``t0``."""
    wall, cpu = now()
    return {"time_s": wall - t0[0], "cpu_s": cpu - t0[1]}


def step_times(world: RandomWorld, sensed: SensedWorld, count: int, rng: np.random.Generator,
               extra: Sequence[BaseGeometry] = ()) -> list[dict[str, float]]:
    """``ReactiveController.step`` in ``world`` seeing ``sensed``, timed (:func:`since`) at ``count`` random free
    poses (off ``extra`` too), each towards a goal up to 3 m away; the map is built by one untimed step first,
    so every timed step reuses it."""
    controller = ReactiveController(world.workspace, world.robot_radius, 0.5, 1.5, 3.0)
    free = free_poses(world, world.robot_radius + controller.params.field_margin, count + 1, rng, extra)
    controller.step(free[0], sensed, free[0][:2])
    out: list[dict[str, float]] = []
    for pose in free[1:]:
        goal = pose[:2] + rng.uniform(-3.0, 3.0, 2)
        t0 = now()
        controller.step(pose, sensed, goal)
        out.append(since(t0))
    return out
