"""Seeded random variants of a scenario for Monte Carlo studies.

From a base scenario (a built-in name or a TOML path) the generator keeps the workspace, known
obstacles, regions, robot, task and parameters, and draws

- ``n ~ U{n_min, …, n_max}`` unknown obstacles, each a circle, an ellipse or a rotated rectangle
  (convex) with half-size ``~ U(size_min, size_max)``, centred uniformly in the workspace's bounding
  box, accepted only if it lies inside the workspace and keeps ``clearance`` (m) from the robot's
  start disk, every object's true disk, every region, every known obstacle and every unknown obstacle
  drawn before it (rejection sampling, at most ``max_attempts`` draws per obstacle);
- a prior error per object: ``prior_mean = true_position + prior_error_scale · L z`` (redrawn while it
  falls outside the workspace or inside a known obstacle, which the loader refuses) with
  ``L Lᵀ = prior_cov`` and ``z ~ N(0, I)`` (scale 1: the truth is a sample of the prior, so it lies in
  the 3-σ ellipse with probability ``1 − e^{−9/2} ≈ 0.989``).

The result is built and validated by the scenario loader (:func:`rip_opt.world.parse_scenario`);
the same base, seed and settings give the same scenario.
"""

from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from shapely import affinity
from shapely.geometry import Point, Polygon
from shapely.geometry.base import BaseGeometry

from rip_opt.errors import ScenarioError
from rip_opt.sweep.errors import SweepError
from rip_opt.world import Scenario, parse_scenario
from rip_opt.world.files import regular_file
from rip_opt.world.scenario import SCENARIO_PACKAGE

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


@dataclass(frozen=True)
class Randomisation:
    """Settings of :func:`random_scenario` (module docstring)."""

    n_min: int = 2
    n_max: int = 4
    size_min: float = 0.2
    size_max: float = 0.5
    clearance: float = 0.6
    prior_error_scale: float = 1.0
    max_attempts: int = 500

    def __post_init__(self) -> None:
        if not (isinstance(self.n_min, int) and isinstance(self.n_max, int) and 0 <= self.n_min <= self.n_max):
            raise SweepError(f"need integers 0 <= n_min <= n_max, got {self.n_min}, {self.n_max}")
        if not (0 < self.size_min <= self.size_max and math.isfinite(self.size_max)):
            raise SweepError(f"need 0 < size_min <= size_max, got {self.size_min}, {self.size_max}")
        if not (self.clearance >= 0 and self.prior_error_scale >= 0 and self.max_attempts >= 1):
            raise SweepError("clearance and prior_error_scale must be >= 0 and max_attempts >= 1")


def base_document(base: str | Path) -> dict[str, Any]:
    """The parsed TOML document of a built-in scenario name or a scenario file."""
    path = Path(base)
    if path.suffix == ".toml":
        text = regular_file(path).read_text(encoding="utf-8")
    else:
        resource = resources.files(SCENARIO_PACKAGE).joinpath(f"{base}.toml")
        if not resource.is_file():
            raise ScenarioError(f"unknown scenario {str(base)!r}: give a .toml path or a built-in name")
        text = resource.read_text(encoding="utf-8")
    return tomllib.loads(text)


def _shape(rng: np.random.Generator, center: tuple[float, float], size: float, name: str
           ) -> tuple[dict[str, Any], BaseGeometry]:
    kind = ("circle", "ellipse", "polygon")[int(rng.integers(0, 3))]
    cx, cy = center
    if kind == "circle":
        return ({"name": name, "type": "circle", "center": [cx, cy], "radius": size}, Point(cx, cy).buffer(size, 32))
    angle = float(rng.uniform(0.0, math.pi))
    aspect = float(rng.uniform(0.4, 1.0))
    if kind == "ellipse":
        semi = [size, size * aspect]
        geometry = affinity.rotate(affinity.scale(Point(0, 0).buffer(1.0, 32), semi[0], semi[1]), angle,
                                   origin=(0, 0), use_radians=True)
        return ({"name": name, "type": "ellipse", "center": [cx, cy], "semi_axes": semi, "angle": angle},
                affinity.translate(geometry, cx, cy))
    c, s = math.cos(angle), math.sin(angle)
    corners = [(size * u, size * aspect * v) for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    vertices = [[cx + c * x - s * y, cy + s * x + c * y] for x, y in corners]
    return {"name": name, "type": "polygon", "vertices": vertices}, Polygon(vertices)


def random_scenario(base: str | Path, seed: int, **settings: Any) -> Scenario:
    """The seeded random variant of ``base`` (module docstring); ``settings`` are :class:`Randomisation` fields."""
    try:
        options = Randomisation(**settings)
    except TypeError as exc:
        raise SweepError(f"random_scenario: {exc}; fields: n_min, n_max, size_min, size_max, clearance, "
                         "prior_error_scale, max_attempts") from exc
    name = str(base)
    document = copy.deepcopy(base_document(name))
    scenario = parse_scenario(document, default_name=name)  # the base itself must be valid
    rng = np.random.default_rng([int(seed), 0x5CE7])
    outline = scenario.workspace.boundary_geometry
    x, y, _ = scenario.robot.start_pose
    keep_out = [Point(x, y).buffer(scenario.robot.radius), *(o.geometry for o in scenario.objects),
                *(r.geometry for r in scenario.workspace.regions), *(o.geometry for o in scenario.workspace.obstacles)]
    xmin, ymin, xmax, ymax = outline.bounds
    entries: list[dict[str, Any]] = []
    for k in range(int(rng.integers(options.n_min, options.n_max + 1))):
        for _ in range(options.max_attempts):
            size = float(rng.uniform(options.size_min, options.size_max))
            center = (float(rng.uniform(xmin, xmax)), float(rng.uniform(ymin, ymax)))
            entry, geometry = _shape(rng, center, size, f"unknown{k + 1}")
            if outline.contains(geometry) and all(geometry.distance(g) >= options.clearance for g in keep_out):
                entries.append(entry)
                keep_out.append(geometry)
                break
        else:
            raise SweepError(f"random_scenario({name!r}, seed={seed}): no room for unknown obstacle {k + 1} after "
                             f"{options.max_attempts} draws; lower n_max, size_max or clearance")
    document["unknown_obstacles"] = entries
    known = [o.geometry for o in scenario.workspace.obstacles]
    for entry in document["objects"]:
        cov = np.asarray(entry["prior_cov"], dtype=float)
        for _ in range(options.max_attempts):  # an estimate in the workspace, outside the known obstacles
            offset = options.prior_error_scale * (np.linalg.cholesky(cov) @ rng.standard_normal(2))
            mean = np.asarray(entry["position"], dtype=float) + offset
            p = Point(float(mean[0]), float(mean[1]))
            if outline.covers(p) and not any(g.covers(p) for g in known):
                break
        else:
            raise SweepError(f"random_scenario({name!r}, seed={seed}): no prior mean for {entry['name']!r} inside the "
                             f"workspace and outside the known obstacles after {options.max_attempts} draws")
        entry["prior_mean"] = [float(v) for v in mean]
    document["name"] = f"{scenario.name}-random-{int(seed)}"
    return parse_scenario(document, default_name=document["name"])
