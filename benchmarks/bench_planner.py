"""Benchmark of the informative tree planner (issue 4).

Measures, in one run:

* ``first_feasible``: time to the first feasible plan on ``front`` (median over seeds; target ≤ 0.2 s);
* ``anytime``: best cost against iterations on ``front`` (median over seeds, the anytime curve);
* ``gap``: cost of the tree against the brute-force optimum over U^{≤F} on small random instances
  (|U| = 9, eight headings and "stay"), for a small and a generous iteration budget;
* ``scaling``: time to first feasible and node expansions per second (target ≥ 2e4) for 1, 5, 10
  objects × 5, 20, 50 obstacles in a 20 m × 20 m workspace.

Rates are per second of the whole plan call (set-up and exact re-score included).  ``expansions_per_s``
counts the attempted extensions (node × input pairs, collision-rejected ones included: the plan's
``expansions``); ``created_per_s`` counts the child nodes actually added to the tree (``nodes − 1``).

Writes benchmarks/results/bench_planner.csv (long format) and bench_planner.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import sys
from pathlib import Path

import numpy as np
from shapely.geometry import MultiPoint

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import markdown_table, run_header, write_csv, write_markdown

from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativeTreePlanner, evaluate_paths, path_cost
from rip_opt.params.planner import TreePlannerParams
from rip_opt.world import PolygonObstacle, SightChecker, Workspace, load_scenario

COLUMNS = ("benchmark", "instance", "setting", "seed", "metric", "value")


def _front(seeds: int, iterations: int, rows: list[dict]) -> tuple[float, dict[int, float], tuple[float, float]]:
    scenario = load_scenario("front")
    belief = Belief.from_objects(scenario.objects)
    firsts = []
    first_planner = InformativeTreePlanner.for_scenario(
        scenario, dataclasses.replace(scenario.planner, stop_at_first=True, time_budget=5.0))
    for seed in range(seeds):
        plan = first_planner.plan(scenario.robot.start_pose, belief, "m1", seed=seed)
        t = plan.time_to_first if plan.time_to_first is not None else float("nan")
        firsts.append(plan.time)
        rows.append(dict(benchmark="first_feasible", instance="front", setting="stop_at_first", seed=seed,
                         metric="time_to_first_s", value=t))
        rows.append(dict(benchmark="first_feasible", instance="front", setting="stop_at_first", seed=seed,
                         metric="plan_call_s", value=plan.time))
    checkpoints = [c for c in (50, 100, 200, 500, 1000, 2000, 5000, 10000, 20000) if c <= iterations]
    curves = []
    rates, created = [], []
    planner = InformativeTreePlanner.for_scenario(
        scenario, dataclasses.replace(scenario.planner, max_iterations=iterations, time_budget=60.0))
    for seed in range(seeds):
        plan = planner.plan(scenario.robot.start_pose, belief, "m1", seed=seed)
        h = plan.history
        curve = []
        for c in checkpoints:
            reached = h[h[:, 0] <= c]
            cost = float(reached[-1, 2]) if reached.shape[0] else float("inf")
            curve.append(cost)
            rows.append(dict(benchmark="anytime", instance="front", setting=f"iterations={c}", seed=seed,
                             metric="best_cost", value=cost))
        rates.append(plan.expansions / plan.time)
        created.append((plan.nodes - 1) / plan.time)
        rows.append(dict(benchmark="anytime", instance="front", setting=f"iterations={iterations}", seed=seed,
                         metric="expansions_per_s", value=rates[-1]))
        rows.append(dict(benchmark="anytime", instance="front", setting=f"iterations={iterations}", seed=seed,
                         metric="created_per_s", value=created[-1]))
        curves.append(curve)
    median_curve = {c: float(np.median([cv[k] for cv in curves])) for k, c in enumerate(checkpoints)}
    return float(np.median(firsts)), median_curve, (float(np.median(rates)), float(np.median(created)))


def _box(name: str, c: np.ndarray, w: float, h: float) -> PolygonObstacle:
    x, y = float(c[0]), float(c[1])
    return PolygonObstacle(name, ((x - w, y - h), (x + w, y - h), (x + w, y + h), (x - w, y + h)))


def _small_instance(rng: np.random.Generator, horizon: int):
    """A 5 m × 4 m world, 1-3 boxes, 1-2 objects; ε set so that a solution needs ≥ F−1 moves; J* by brute force."""
    moves = np.vstack([0.5 * np.column_stack([np.cos(a), np.sin(a)]) for a in [np.pi * np.arange(8) / 4]]
                      + [np.zeros((1, 2))])
    while True:
        start = np.array([rng.uniform(0.6, 1.4), rng.uniform(0.6, 3.4)])
        obstacles = tuple(_box(f"o{k}", rng.uniform([1.5, 0.3], [4.0, 3.7]), rng.uniform(0.1, 0.4),
                               rng.uniform(0.1, 0.6)) for k in range(int(rng.integers(1, 4))))
        ws = Workspace(((0.0, 0.0), (5.0, 0.0), (5.0, 4.0), (0.0, 4.0)), obstacles)
        free = ws.free_space(0.2)
        if not free.contains(start[None])[0]:
            continue
        n_obj = int(rng.integers(1, 3))
        means = np.column_stack([rng.uniform(2.5, 4.7, n_obj), rng.uniform(0.3, 3.7, n_obj)])
        belief = Belief.from_priors([f"m{j}" for j in range(n_obj)], means,
                                    [0.05 * np.eye(2) + 0.1 * (a @ a.T) for a in rng.normal(size=(n_obj, 2, 2))])
        camera = Camera(float(rng.uniform(1.2, 2.0)), 0.02, 0.1)
        sight = SightChecker([o.geometry for o in obstacles])
        best_final, best_cost = [], []
        levels = []
        for length in range(horizon + 1):
            seqs = (np.array(list(itertools.product(range(moves.shape[0]), repeat=length)), dtype=int)
                    if length else np.zeros((1, 0), dtype=int))
            paths = start + np.concatenate([np.zeros((seqs.shape[0], 1, 2)), np.cumsum(moves[seqs], axis=1)], axis=1)
            ok = np.ones(seqs.shape[0], dtype=bool)
            if length:
                a, b = paths[:, :-1].reshape(-1, 2), paths[:, 1:].reshape(-1, 2)
                moving = np.any(a != b, axis=1)
                edge_ok = np.ones(a.shape[0], dtype=bool)
                keys, inverse = np.unique(np.round(np.hstack([a[moving], b[moving]]), 9), axis=0, return_inverse=True)
                edge_ok[moving] = free.segments_free(keys[:, :2], keys[:, 2:])[inverse.reshape(-1)]
                ok = np.all(edge_ok.reshape(seqs.shape[0], length), axis=1)
            dets = evaluate_paths(paths[ok], belief, 0, camera, sight)
            levels.append((dets[:, -1], np.asarray(path_cost(dets))))
            best_final.append(float(dets[:, -1].min()))
        lo, hi = best_final[horizon - 1], best_final[horizon - 2]
        if not hi > 1.5 * lo or hi >= 0.5 * best_final[0]:
            continue
        eps = float(np.sqrt(lo * hi))
        best_cost = [float(c[d <= eps].min()) for d, c in levels if np.any(d <= eps)]
        return ws, start, belief, camera, eps, min(best_cost)


def _gap(instances: int, horizon: int, budgets: tuple[int, ...], rows: list[dict]) -> dict[int, list[float]]:
    rng = np.random.default_rng(4)
    ratios: dict[int, list[float]] = {b: [] for b in budgets}
    for k in range(instances):
        ws, start, belief, camera, eps, j_star = _small_instance(rng, horizon)
        for budget in budgets:
            params = TreePlannerParams(n_headings=8, step=0.5, epsilon=eps, max_depth=horizon, max_iterations=budget,
                                       time_budget=30.0, objects_as_obstacles=False, seed=k)
            planner = InformativeTreePlanner(ws, camera, params, robot_radius=0.2,
                                             object_radii={n: 0.1 for n in belief.names})
            plan = planner.plan(start, belief, "m0")
            ratio = plan.cost / j_star if plan.localised else float("inf")
            ratios[budget].append(ratio)
            rows.append(dict(benchmark="gap", instance=f"small{k}", setting=f"iterations={budget}", seed=k,
                             metric="cost_ratio", value=ratio))
    return ratios


def _random_polygons(rng: np.random.Generator, count: int, start: np.ndarray) -> list[PolygonObstacle]:
    out: list[PolygonObstacle] = []
    while len(out) < count:
        c = rng.uniform(1.0, 19.0, 2)
        if np.linalg.norm(c - start) < 2.0:
            continue
        angles = np.sort(rng.uniform(0, 2 * np.pi, 6))
        pts = c + np.c_[np.cos(angles), np.sin(angles)] * rng.uniform(0.2, 0.8, (6, 1))
        hull = tuple((float(x), float(y)) for x, y in MultiPoint(pts).convex_hull.exterior.coords)[:-1]
        out.append(PolygonObstacle(f"p{len(out)}", hull))
    return out


def _scaling(seeds: int, iterations: int, rows: list[dict]) -> dict[tuple[int, int], tuple[float, float, float]]:
    out = {}
    start = np.array([1.0, 1.0])
    for n_obj, n_obs in itertools.product((1, 5, 10), (5, 20, 50)):
        firsts, rates, created = [], [], []
        for seed in range(seeds):
            rng = np.random.default_rng(100 * n_obj + n_obs + 7919 * seed)
            obstacles = _random_polygons(rng, n_obs, start)
            ws = Workspace(((0, 0), (20, 0), (20, 20), (0, 20)), tuple(obstacles))
            free = ws.free_space(0.25)
            means: list[np.ndarray] = []
            while len(means) < n_obj:
                m = rng.uniform(2.0, 19.0, 2)
                if free.contains(m[None])[0] and np.linalg.norm(m - start) > 6.0:
                    means.append(m)
            belief = Belief.from_priors([f"m{j}" for j in range(n_obj)], means, [0.3 * np.eye(2)] * n_obj)
            params = TreePlannerParams(max_iterations=iterations, time_budget=30.0, seed=seed,
                                       objects_as_obstacles=False)
            planner = InformativeTreePlanner(ws, Camera(3.0), params, robot_radius=0.25,
                                             object_radii={n: 0.2 for n in belief.names})
            plan = planner.plan(start, belief, "m0")
            first = plan.time_to_first if plan.time_to_first is not None else float("nan")
            rate = plan.expansions / plan.time
            firsts.append(first)
            rates.append(rate)
            created.append((plan.nodes - 1) / plan.time)
            setting = f"objects={n_obj},obstacles={n_obs}"
            rows.append(dict(benchmark="scaling", instance="random20x20", setting=setting, seed=seed,
                             metric="time_to_first_s", value=first))
            rows.append(dict(benchmark="scaling", instance="random20x20", setting=setting, seed=seed,
                             metric="expansions_per_s", value=rate))
            rows.append(dict(benchmark="scaling", instance="random20x20", setting=setting, seed=seed,
                             metric="created_per_s", value=created[-1]))
        out[(n_obj, n_obs)] = (float(np.nanmedian(firsts)) if np.any(np.isfinite(firsts)) else float("nan"),
                               float(np.median(rates)), float(np.median(created)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small sizes, seconds")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"))
    args = parser.parse_args(argv)
    quick = args.quick
    rows: list[dict] = []
    first_median, curve, front_rates = _front(3 if quick else 21, 1000 if quick else 20000, rows)
    gap_budgets = (100, 2000) if quick else (300, 20000)
    ratios = _gap(2 if quick else 20, 4 if quick else 5, gap_budgets, rows)
    scaling = _scaling(1 if quick else 5, 200 if quick else 2000, rows)

    out = Path(args.out)
    write_csv(out / "bench_planner.csv", rows, COLUMNS)
    body = [
        "## First feasible plan on `front` (target ≤ 0.2 s median)",
        markdown_table(["median plan call with stop_at_first [s]"], [[first_median]]),
        "## Anytime curve on `front` (median best cost over seeds)",
        markdown_table(["iterations", "best cost J"], [[c, v] for c, v in curve.items()]),
        "## Expansion rate on `front` (median over the anytime runs; target ≥ 2e4/s)",
        markdown_table(["median expansions/s", "median created nodes/s"], [list(front_rates)]),
        "## Gap to the brute-force optimum (cost / J*)",
        markdown_table(["iterations", "median", "max", "share ≤ 1.05"],
                       [[b, float(np.median(r)), float(np.max(r)), float(np.mean(np.asarray(r) <= 1.05))]
                        for b, r in ratios.items()]),
        "## Scaling (20 m × 20 m, random obstacles; target ≥ 2e4 expansions/s)",
        markdown_table(["objects", "obstacles", "median time to first [s]", "median expansions/s",
                        "median created nodes/s"],
                       [[k[0], k[1], v[0], v[1], v[2]] for k, v in scaling.items()]),
    ]
    write_markdown(out / "bench_planner.md", "Informative tree planner benchmark" + (" (quick)" if quick else ""),
                   run_header(("numpy", "shapely")), body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
