"""Seeded random missions with random tasks, for the soundness checks (issue 11).

A soundness mission is a random variant of a scenario family (:func:`rip_opt.sweep.random_scenarios
.random_scenario`) plus, for the one-object families, a second object ``m2`` (drawn either at a free
spot or lying inside region ``l1``, where another object may have to go), and a random co-safe task
over the scenario's objects ``O`` and regions ``R`` from these templates (``a ≠ b ∈ O``, ``r ≠ s ∈ R``
when there are two; ``place(a, r) = F(grasp(a) & F release(a, r))``):

    sequence      place(a, r)                           two           place(a, r) & place(b, s)
    disjunction   place(a, r) | place(a, s)             order         F(grasp(a) & F(release(a, r) & place(b, s)))
    no grasp      place(a, r) & G !grasp(b)             no release    (place(a, r) | place(a, s)) & G !release(a, r)

Tasks may be infeasible in the world drawn (e.g. ``G !grasp(m2)`` while ``m2`` lies in the region):
a sound run then fails with a reason, it never reports success with a word the task rejects.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point

from rip_opt.world import Scenario
from rip_opt.world.scenario import validate_scenario
from rip_opt.world.shapes import MovableObject

SOUNDNESS_FAMILIES = ("front", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint", "rearrangement")
TEMPLATES = ("sequence", "two", "disjunction", "order", "no_grasp", "no_release")


@dataclass(frozen=True)
class SoundnessMission:
    """A random scenario with its random task (already set as the scenario's task) and how both were drawn."""

    scenario: Scenario
    template: str
    m2_in_region: bool


def _place(a: str, r: str) -> str:
    return f"F(grasp({a}) & F release({a}, {r}))"


def random_task(objects: tuple[str, ...], regions: tuple[str, ...], rng: np.random.Generator,
                template: str | None = None) -> tuple[str, str]:
    """A random task of one of :data:`TEMPLATES` (module docstring) and the template's name."""
    kinds = [t for t in TEMPLATES if len(objects) > 1 or t not in ("two", "order", "no_grasp")]
    if len(regions) < 2:
        kinds = [t for t in kinds if t not in ("disjunction", "no_release")]
    kind = template if template is not None else kinds[int(rng.integers(len(kinds)))]
    a, b = (list(rng.permutation(objects)) * 2)[:2]
    r, s = (list(rng.permutation(regions)) * 2)[:2]
    task = {
        "sequence": lambda: _place(a, r),
        "two": lambda: f"{_place(a, r)} & {_place(b, s)}",
        "disjunction": lambda: f"{_place(a, r)} | {_place(a, s)}",
        "order": lambda: f"F(grasp({a}) & F(release({a}, {r}) & {_place(b, s)}))",
        "no_grasp": lambda: f"{_place(a, r)} & G !grasp({b})",
        "no_release": lambda: f"({_place(a, r)} | {_place(a, s)}) & G !release({a}, {r})",
    }[kind]()
    return task, kind


def _second_object(scenario: Scenario, rng: np.random.Generator, in_region: bool) -> MovableObject | None:
    """``m2`` (radius 0.2 m, well-known prior) inside ``l1`` or at a free spot clear of everything else."""
    outline = scenario.workspace.boundary_geometry
    taken = [*(o.geometry for o in scenario.all_obstacles),
             *(Point(o.true_position).buffer(o.radius + 0.6) for o in scenario.objects),
             Point(scenario.robot.start_pose[:2]).buffer(scenario.robot.radius + 0.8)]
    region = scenario.workspace.regions[0].geometry
    area = region.buffer(-0.25) if in_region else outline.buffer(-0.7)
    xmin, ymin, xmax, ymax = area.bounds
    for _ in range(500):
        p = np.array([rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)])
        point = Point(p)
        if not area.contains(point) or any(g.distance(point) < 0.5 for g in taken):
            continue
        if not in_region and any(r.geometry.distance(point) < 0.5 for r in scenario.workspace.regions):
            continue
        mean = p + rng.normal(0.0, 0.05, 2)
        return MovableObject("m2", 0.2, (float(p[0]), float(p[1])), (float(mean[0]), float(mean[1])),
                             ((0.01, 0.0), (0.0, 0.01)))
    return None


def soundness_mission(family: str, seed: int, template: str | None = None) -> SoundnessMission:
    """The seeded random mission of ``family`` (module docstring); the same arguments give the same mission."""
    from rip_opt.sweep.random_scenarios import random_scenario

    scenario = random_scenario(family, seed)
    rng = np.random.default_rng([seed, 11])
    in_region = bool(rng.random() < 0.5)
    if len(scenario.objects) == 1:
        extra = _second_object(scenario, rng, in_region)
        if extra is not None:
            scenario = dataclasses.replace(scenario, objects=(*scenario.objects, extra))
        else:
            in_region = False
    else:
        in_region = False
    task, kind = random_task(scenario.object_names, scenario.region_names, rng, template)
    scenario = dataclasses.replace(scenario, task=task, name=f"{family}-sound-{seed}")
    validate_scenario(scenario)
    return SoundnessMission(scenario, kind, in_region)
