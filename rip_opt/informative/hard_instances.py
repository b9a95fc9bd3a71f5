"""Seeded hard instances of the informative planning problem (issues 11 and 18).

Each instance is a 6 m × 5 m room with the robot on the left and 1–3 objects on the right; 1–3 thin walls
stand across the line of sight from the start to the target; the camera is noisy (``σ0`` 3–8 cm,
``κ`` 0.08–0.15, range 1.5–2.5 m); the joint prior is correlated,

    Σ0 = L (C ⊗ I₂) Lᵀ,   L = blockdiag(L_j),  L_j L_jᵀ = the object's own 2×2 prior,
    C = the objects' correlation matrix (off-diagonal entries of magnitude 0.5–0.9, C ≻ 0),

and ``ε`` is a fraction 0.02–0.1 of ``det Σ_i`` after one reading from the best viewpoint (the nearest
free point that sees the target), so several readings are needed.  Instance ``seed`` has
``1 + seed mod 3`` objects.  Only instances whose lower bound is finite are returned (the generator
redraws otherwise, deterministically).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import shapely

from rip_opt.belief import Belief, Camera
from rip_opt.errors import RipOptError
from rip_opt.informative.lower_bound import BoundModel, LowerBound, lower_bound
from rip_opt.informative.model import build_world
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world.shapes import PolygonObstacle
from rip_opt.world.workspace import Workspace

if TYPE_CHECKING:
    from rip_opt.informative.plan import InformativePlan
    from rip_opt.informative.planner import InformativeTreePlanner

ROOM = ((0.0, 0.0), (6.0, 0.0), (6.0, 5.0), (0.0, 5.0))
ROBOT_RADIUS = 0.2
OBJECT_RADIUS = 0.15


@dataclass(frozen=True, eq=False)
class HardInstance:
    """One instance: the planner's inputs for object ``target`` (``params`` are the defaults with ``ε``)."""

    seed: int
    workspace: Workspace
    start: np.ndarray
    belief: Belief
    target: str
    camera: Camera
    params: TreePlannerParams
    robot_radius: float = ROBOT_RADIUS
    object_radius: float = OBJECT_RADIUS

    @property
    def object_radii(self) -> dict[str, float]:
        return {name: self.object_radius for name in self.belief.names}

    @property
    def n_objects(self) -> int:
        return self.belief.n_objects

    @property
    def n_walls(self) -> int:
        return len(self.workspace.obstacles)

    def bound(self, step: float | None = None, *, tighten: bool = False) -> LowerBound:
        """The certified lower bound of this instance (moves of at most ``step``, default the tree's), tightened
        by the chord reach when ``tighten``."""
        return lower_bound(self.start, self.belief, self.target, workspace=self.workspace, camera=self.camera,
                           robot_radius=self.robot_radius, object_radii=self.object_radii,
                           step=self.params.step if step is None else step, epsilon=self.params.epsilon,
                           tighten=tighten)


def _wall(rng: np.random.Generator, center: np.ndarray, name: str) -> PolygonObstacle:
    length = rng.uniform(1.0, 2.0)
    thick = rng.uniform(0.08, 0.15)
    angle = math.pi / 2 + rng.uniform(-0.5, 0.5)
    d = np.array([math.cos(angle), math.sin(angle)])
    n = np.array([-d[1], d[0]])
    corners = [center + sa * 0.5 * length * d + sb * 0.5 * thick * n for sa, sb in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    return PolygonObstacle(name, tuple((float(p[0]), float(p[1])) for p in corners))


def _prior(rng: np.random.Generator, n: int) -> np.ndarray:
    blocks = []
    for _ in range(n):
        a = rng.normal(size=(2, 2))
        blocks.append(np.linalg.cholesky(rng.uniform(0.05, 0.2) * np.eye(2) + 0.1 * a @ a.T))
    corr = np.eye(n)
    for j in range(n):
        for k in range(j + 1, n):
            corr[j, k] = corr[k, j] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 0.9)
    while np.min(np.linalg.eigvalsh(corr)) < 0.05:
        corr = 0.5 * (corr + np.eye(n))
    big = np.zeros((2 * n, 2 * n))
    for j, blk in enumerate(blocks):
        big[2 * j:2 * j + 2, 2 * j:2 * j + 2] = blk
    cov = big @ np.kron(corr, np.eye(2)) @ big.T
    return 0.5 * (cov + cov.T)


def hard_instance(seed: int) -> HardInstance:
    """The hard instance number ``seed`` (module docstring); deterministic."""
    rng = np.random.default_rng([18, 11, int(seed)])
    n_obj = 1 + int(seed) % 3
    while True:
        start = np.array([rng.uniform(0.5, 1.3), rng.uniform(0.5, 4.5)])
        means: list[np.ndarray] = []
        while len(means) < n_obj:
            m = np.array([rng.uniform(3.8, 5.6), rng.uniform(0.5, 4.5)])
            if all(np.linalg.norm(m - q) > 0.7 for q in means):
                means.append(m)
        target = means[0]
        walls = []
        for w in range(int(rng.integers(1, 4))):
            x = rng.uniform(2.2, 3.4)
            t = (x - start[0]) / (target[0] - start[0])
            y = start[1] + t * (target[1] - start[1]) + rng.uniform(-0.5, 0.5)
            walls.append(_wall(rng, np.array([x, y]), f"wall{w}"))
        ws = Workspace(ROOM, tuple(walls))
        names = [f"m{j}" for j in range(n_obj)]
        cov = _prior(rng, n_obj)
        belief = Belief(tuple(names), np.array(means), cov)
        camera = Camera(float(rng.uniform(1.5, 2.5)), float(rng.uniform(0.03, 0.08)), float(rng.uniform(0.08, 0.15)))
        radii = dict.fromkeys(names, OBJECT_RADIUS)
        world = build_world(ws, (), ROBOT_RADIUS, belief, radii, 0, True)
        if not bool(world.tree_space.contains(start[None, :])[0]):
            continue
        if any(w.geometry.distance(shapely.Point(*m)) < OBJECT_RADIUS + 0.05 for w in walls for m in means):
            continue
        # ε: a fraction of det Σ_i after one reading from the best viewpoint
        model = BoundModel(world, ws.boundary_geometry, start, belief, 0, camera, TreePlannerParams().step)
        d_best = model.limit_distance[0]
        if not math.isfinite(d_best):
            continue
        s2 = (camera.sigma0 + camera.kappa * d_best) ** 2
        omega = np.linalg.inv(cov)
        omega[0, 0] += 1.0 / s2
        omega[1, 1] += 1.0 / s2
        one = np.linalg.inv(omega)[:2, :2]
        epsilon = float(np.linalg.det(one) * rng.uniform(0.02, 0.1))
        params = dataclasses.replace(TreePlannerParams(), epsilon=epsilon)
        inst = HardInstance(int(seed), ws, start, belief, "m0", camera, params)
        bound = inst.bound()
        if bound.finite and bound.horizon is not None and bound.horizon <= 40:
            return inst


def refined_or_tree(planner: InformativeTreePlanner, plan: InformativePlan,
                    belief: Belief) -> tuple[InformativePlan, float]:
    """``planner.refine(plan, belief)`` where there is something to refine (a successful plan with at
    least one move), the tree plan itself when the refinement raises; with the seconds it took."""
    if not (plan.succeeded and plan.horizon >= 1):
        return plan, 0.0
    t0 = time.perf_counter()
    try:
        final = planner.refine(plan, belief)
    except RipOptError:
        final = plan
    return final, time.perf_counter() - t0


def _gap(cost: float, bound: float) -> float:
    return cost / bound if bound > 0 else math.inf


def default_run(seed: int, *, refine: bool = True) -> dict[str, float | str]:
    """The default planner (then the refinement, when ``refine``) on instance ``seed`` with its certificate.

    Keys: ``lower_bound``, ``min_horizon``, ``bound_s`` (the certificate the plan carries and the seconds the
    planner spent on it, the chord-reach tightening included when it ran),
    ``plan_status``, ``tree_cost``, ``tree_gap`` (``J / LB``), ``final_cost``, ``final_gap`` (after the
    refinement; the tree's when not refined), ``horizon``, ``iterations``, ``escalations``, ``plan_s``,
    ``refine_s``, ``n_objects``, ``n_walls``.
    """
    from rip_opt.informative.planner import InformativeTreePlanner

    inst = hard_instance(seed)
    planner = InformativeTreePlanner(inst.workspace, inst.camera, inst.params, robot_radius=inst.robot_radius,
                                     object_radii=inst.object_radii)
    plan = planner.plan(inst.start, inst.belief, inst.target, seed=seed)
    final, refine_s = refined_or_tree(planner, plan, inst.belief) if refine else (plan, 0.0)
    tree_cost = plan.cost if plan.localised else math.inf
    final_cost = final.cost if final.localised else math.inf
    bound = plan.lower_bound
    return {"n_objects": float(inst.n_objects), "n_walls": float(inst.n_walls), "lower_bound": bound,
            "min_horizon": float(plan.min_horizon if plan.min_horizon is not None else -1),
            "bound_s": plan.bound_time,
            "plan_status": plan.status.value, "tree_cost": tree_cost, "tree_gap": _gap(tree_cost, bound),
            "final_cost": final_cost, "final_gap": _gap(final_cost, bound), "horizon": float(plan.horizon),
            "iterations": float(plan.iterations), "escalations": float(plan.escalations), "plan_s": plan.time,
            "refine_s": refine_s}
