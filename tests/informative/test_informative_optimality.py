"""The tree planner against an exhaustive search over U^{≤F} on small instances.

The reference enumerates every input sequence of length 0..F (|U| = 9: eight headings and "stay"),
rejects those with a segment outside free space (FreeSpace.segments_free on all edges of a level at
once), scores the rest with the foundation's camera and closed-form Kalman update (measurement at
every waypoint, J = Σ_{k=0}^{F} det Σ_i(k+1), feasible iff det Σ_i(F+1) ≤ ε) and takes the optimum J*.
"""

from __future__ import annotations

import numpy as np
import pytest

from rip_opt.belief import Belief, Camera, riccati_map, update_blocks
from rip_opt.informative import InformativeTreePlanner
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import PolygonObstacle, SightChecker, Workspace

HORIZON = 5
STEP = 0.5
RADIUS = 0.2
MOVES = np.vstack([STEP * np.column_stack([np.cos(a), np.sin(a)]) for a in [2 * np.pi * np.arange(8) / 8]]
                  + [np.zeros((1, 2))])


def _box(name: str, cx: float, cy: float, w: float, h: float) -> PolygonObstacle:
    return PolygonObstacle(name, ((cx - w, cy - h), (cx + w, cy - h), (cx + w, cy + h), (cx - w, cy + h)))


def _brute_force_levels(start, belief, target, camera, sight, free):
    """Per length L = 0..F: arrays of (final det, cost) of every collision-free sequence of length L."""
    joint = not belief.is_block_diagonal
    pos = start[None, :]
    if joint:
        cov = riccati_map(pos, belief.covariance, belief.mean, camera, sight)
    else:
        cov = belief.marginal_cov(target)[None]
        vis = camera.visibility(pos, belief.mean[target:target + 1], sight)[:, 0]
        s2 = camera.noise_variance(np.linalg.norm(pos - belief.mean[target], axis=1))
        cov = update_blocks(cov, s2, vis)

    def det_of(c):
        b = c[:, 2 * target:2 * target + 2, 2 * target:2 * target + 2] if joint else c
        return b[:, 0, 0] * b[:, 1, 1] - b[:, 0, 1] * b[:, 1, 0]

    cost = det_of(cov)
    levels = [(det_of(cov), cost.copy())]
    for _ in range(HORIZON):
        n = pos.shape[0]
        new = (pos[:, None, :] + MOVES[None, :, :]).reshape(-1, 2)
        parent = np.repeat(np.arange(n), MOVES.shape[0])
        is_stay = np.tile(np.all(MOVES == 0, axis=1), n)
        ok = np.ones(new.shape[0], dtype=bool)
        # unique edges only (many sequences share them)
        keys = np.round(np.hstack([pos[parent], new]), 9)
        uniq, inverse = np.unique(keys[~is_stay], axis=0, return_inverse=True)
        ok[~is_stay] = free.segments_free(uniq[:, :2], uniq[:, 2:])[inverse.reshape(-1)]
        new, parent = new[ok], parent[ok]
        if joint:
            cov = riccati_map(new, cov[parent], belief.mean, camera, sight)
        else:
            upos, uinv = np.unique(np.round(new, 9), axis=0, return_inverse=True)
            vis = camera.visibility(upos, belief.mean[target:target + 1], sight)[:, 0][uinv.reshape(-1)]
            s2 = camera.noise_variance(np.linalg.norm(upos - belief.mean[target], axis=1))[uinv.reshape(-1)]
            cov = update_blocks(cov[parent], s2, vis)
        d = det_of(cov)
        cost = cost[parent] + d
        pos = new
        levels.append((d, cost.copy()))
    return levels


def _instance(seed: int):
    """A random small instance whose solutions need several measurements, with its optimum J*."""
    rng = np.random.default_rng(1000 + seed)
    while True:
        ws_obstacles = []
        start = np.array([rng.uniform(0.6, 1.4), rng.uniform(0.6, 3.4)])
        for k in range(int(rng.integers(1, 4))):
            c = rng.uniform([1.5, 0.3], [4.0, 3.7])
            ws_obstacles.append(_box(f"o{k}", c[0], c[1], rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.6)))
        ws = Workspace(((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)), tuple(ws_obstacles))
        free = ws.free_space(RADIUS)
        if not free.contains(start[None])[0]:
            continue
        n_obj = int(rng.integers(1, 3))
        means = np.column_stack([rng.uniform(2.5, 4.7, n_obj), rng.uniform(0.3, 3.7, n_obj)])
        covs = []
        for _ in range(n_obj):
            a = rng.normal(size=(2, 2))
            covs.append(0.05 * np.eye(2) + 0.1 * a @ a.T)
        cov = np.zeros((2 * n_obj, 2 * n_obj))
        for j in range(n_obj):
            cov[2 * j:2 * j + 2, 2 * j:2 * j + 2] = covs[j]
        if n_obj == 2 and seed % 3 == 0:  # correlated prior: the joint map
            cross = 0.3 * np.sqrt(np.outer(np.diag(covs[0]), np.diag(covs[1])))
            cov[0:2, 2:4] = cross
            cov[2:4, 0:2] = cross.T
        belief = Belief([f"m{j}" for j in range(n_obj)], means, cov)
        camera = Camera(sensing_range=float(rng.uniform(1.2, 2.0)), sigma0=0.02, kappa=0.1)
        sight = SightChecker([o.geometry for o in ws_obstacles])
        levels = _brute_force_levels(start, belief, 0, camera, sight, free)
        min_det = np.array([lv[0].min() for lv in levels])
        # ε between the best final det of F-2 and F-1 moves: a solution needs at least F-1 moves,
        # and several of its measurements must see the object.
        lo, hi = min_det[HORIZON - 1], min_det[HORIZON - 2]
        if not hi > 1.5 * lo or hi >= 0.5 * min_det[0]:
            continue
        eps = float(np.sqrt(lo * hi))
        j_star = min(float(cost[d <= eps].min()) for d, cost in levels if np.any(d <= eps))
        return ws, start, belief, camera, eps, j_star


@pytest.fixture(scope="module")
def results():
    out = []
    for seed in range(30):
        ws, start, belief, camera, eps, j_star = _instance(seed)
        params = TreePlannerParams(n_headings=8, step=STEP, include_stay=True, epsilon=eps, max_depth=HORIZON,
                                   max_iterations=20000, time_budget=10.0, objects_as_obstacles=False, seed=seed,
                                   geodesic_seeds=False)  # the brute force is over U: seeds' moves are not in U
        radii = {name: 0.1 for name in belief.names}
        planner = InformativeTreePlanner(ws, camera, params, robot_radius=RADIUS, object_radii=radii)
        plan = planner.plan(start, belief, "m0")
        out.append((plan, j_star, eps, belief.is_block_diagonal))
    return out


def test_tree_reaches_the_brute_force_optimum(results):
    ratios = []
    for plan, j_star, eps, _ in results:
        assert plan.localised, "a feasible sequence exists, the tree must find one with a generous budget"
        assert plan.final_det <= eps
        assert plan.horizon <= HORIZON
        assert plan.cost >= j_star * (1 - 1e-9), "the tree cannot beat the exhaustive search"
        ratios.append(plan.cost / j_star)
    ratios = np.array(ratios)
    assert np.mean(ratios <= 1.05) >= 0.9, f"cost / J* per instance: {np.round(ratios, 4)}"


def test_instances_cover_the_joint_map_and_several_measurements(results):
    assert any(not block for *_, block in results), "some instances must use a correlated (joint) prior"
    for plan, *_ in results:
        seen = np.flatnonzero(np.diff(plan.dets) < 0)
        assert plan.horizon >= HORIZON - 1
        assert seen.size >= 1
