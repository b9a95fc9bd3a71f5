"""Benchmark of the refinement of informative tree plans (DESIGN §6, §11; issue 6).

For seeded corridor instances (:func:`rip_opt.informative.refine_instances.random_instance`) at
nominal horizons 10, 20 and 40 (the object starts about ``range + 0.8 · step · F`` away), the tree
planner plans (seed = instance seed) and :func:`rip_opt.informative.refine.refine` refines with one
solver cache for the whole run.  Per instance the CSV holds two rows, ``tree`` and ``returned`` (the
plan refine returns: the refined path when accepted, else the tree's), with the exact paper cost
``J = Σ det Σ_i(k+1)``, ``Σ log det Σ_i(k+1)`` of the returned path, ``Σ log det`` of the refined
candidate at the tree's horizon (before trailing waypoints are dropped, term for term comparable
with the tree's), the outcome, IPOPT's status, time (all continuation stages) and the refine time.

Per horizon the table gives the acceptance rate, the median relative reduction ``1 − J_ret/J_tree``
with its quartiles, the share of instances whose refined ``Σ log det`` (same horizon) is below the
tree's, and the median IPOPT and refine times.  Targets: median reduction ≥ 10 %, ``Σ log det``
lower on ≥ 90 % of instances, IPOPT ≤ 0.2 s median at horizon 20.

The table also gives the straight-run bound: no path enters the sensing range in fewer than
``⌈(‖x0 − μ‖ − range)/δ⌉`` moves and every waypoint out of range costs ``det Σ_i(0)``, so
``1 − bound/F_tree`` approximates the largest reduction any refinement could reach on an instance;
"at bound" is the share of returned plans whose horizon equals it.  ``--ablation`` also refines
every tree plan with the second start switched off (``horizon_reduction = false``, rows
``first_start``) and reports that reduction from the same run.

    python benchmarks/bench_refine.py [--quick] [--seeds N] [--horizons 10,20,40] [--ablation] [--out-dir D]
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown
from rip_opt.formulations.info_refine import InfoRefineSolverCache

from rip_opt.informative.planner import InformativeTreePlanner
from rip_opt.informative.refine import RefinementRecord, refine, steps_lower_bound
from rip_opt.informative.refine_instances import random_instance
from rip_opt.params.planner import TreePlannerParams
from rip_opt.params.refine import RefineParams

CSV_COLUMNS = [
    "horizon_nominal", "seed", "instance", "method", "horizon", "status", "outcome", "cost", "log_det_cost",
    "log_det_cost_same_horizon", "final_det", "ipopt_status", "ipopt_iterations", "ipopt_time_s",
    "refine_time_s", "tree_time_s", "steps_bound",
]
TARGET_REDUCTION = 0.10
TARGET_LOG_DET_SHARE = 0.90
TARGET_IPOPT_F20_S = 0.2


def run(seeds: int, horizons: Sequence[int], tree_iterations: int, ablation: bool = False) -> list[dict[str, Any]]:
    """The CSV rows of every instance (module docstring)."""
    cache = InfoRefineSolverCache(max_entries=64)
    variants: list[tuple[str, RefineParams]] = [("returned", RefineParams())]
    if ablation:
        variants.append(("first_start", RefineParams(horizon_reduction=False)))
    rows: list[dict[str, Any]] = []
    for horizon in horizons:
        for seed in range(seeds):
            instance = random_instance(seed, horizon)
            params = TreePlannerParams(max_iterations=tree_iterations, time_budget=30.0, seed=seed)
            planner = InformativeTreePlanner(instance.workspace, instance.camera, params,
                                             robot_radius=instance.robot_radius, object_radii=instance.object_radii)
            tree = planner.plan(instance.start, instance.belief, instance.object_id)
            bound = steps_lower_bound(instance.start, instance.belief.mean[0], instance.camera.sensing_range,
                                      params.step)
            common = {"horizon_nominal": horizon, "seed": seed, "instance": instance.name,
                      "status": tree.status.value, "tree_time_s": tree.time, "steps_bound": bound}
            tree_row = {**common, "method": "tree", "horizon": tree.horizon, "cost": tree.cost,
                        "log_det_cost": tree.log_det_cost, "log_det_cost_same_horizon": tree.log_det_cost,
                        "final_det": tree.final_det}
            rows.append(tree_row)
            for method, refine_params in variants:
                start = time.perf_counter()
                out = refine(tree, instance.workspace, instance.camera, instance.belief,
                             robot_radius=instance.robot_radius, object_radii=instance.object_radii, cache=cache,
                             params=refine_params)
                refine_time = time.perf_counter() - start
                record = RefinementRecord.of(out)
                tree_row.setdefault("outcome", record.outcome.value)  # the default refinement's outcome
                rows.append({**common, "method": method, "outcome": record.outcome.value, "horizon": out.horizon,
                             "cost": out.cost, "log_det_cost": out.log_det_cost,
                             "log_det_cost_same_horizon": record.candidate_log_det_cost_full if record.accepted
                             else tree.log_det_cost,
                             "final_det": out.final_det, "ipopt_status": record.ipopt_status,
                             "ipopt_iterations": record.ipopt_iterations, "ipopt_time_s": record.ipopt_time,
                             "refine_time_s": refine_time})
    return rows


def summarise(rows: Sequence[dict[str, Any]], method: str = "returned") -> dict[int, dict[str, float]]:
    """Per nominal horizon: acceptance, cost reduction quartiles, log-det share, median times (of ``method``)."""
    out: dict[int, dict[str, float]] = {}
    for horizon in sorted({int(r["horizon_nominal"]) for r in rows}):
        tree = [r for r in rows if r["horizon_nominal"] == horizon and r["method"] == "tree"
                and r["status"] == "success"]
        ret = {r["instance"]: r for r in rows if r["horizon_nominal"] == horizon and r["method"] == method}
        pairs = [(t, ret[t["instance"]]) for t in tree]
        if not pairs:
            continue
        reduction = np.array([1.0 - r["cost"] / t["cost"] for t, r in pairs])
        lower = np.array([r["log_det_cost_same_horizon"] < t["log_det_cost"] for t, r in pairs])
        solved = [r for _, r in pairs if r["ipopt_status"]]
        out[horizon] = {
            "n": len(pairs),
            "tree_F": float(np.median([t["horizon"] for t, _ in pairs])),
            "accepted": float(np.mean([r["outcome"] == "accepted" for _, r in pairs])),
            "reduction_median": float(np.median(reduction)),
            "reduction_q25": float(np.quantile(reduction, 0.25)),
            "reduction_q75": float(np.quantile(reduction, 0.75)),
            "log_det_lower": float(np.mean(lower)),
            "ipopt_median": float(np.median([r["ipopt_time_s"] for r in solved])) if solved else math.nan,
            "refine_median": float(np.median([r["refine_time_s"] for _, r in pairs])),
            "tree_median": float(np.median([t["tree_time_s"] for t, _ in pairs])),
            "bound_reduction_median": float(np.median([1.0 - t["steps_bound"] / t["horizon"] for t, _ in pairs])),
            "at_bound": float(np.mean([r["horizon"] == t["steps_bound"] for t, r in pairs])),
        }
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a few small instances, finishes in seconds")
    parser.add_argument("--seeds", type=int, default=None, help="instances per horizon")
    parser.add_argument("--horizons", type=str, default=None, help="comma-separated nominal horizons")
    parser.add_argument("--tree-iterations", type=int, default=None, help="tree planner iterations")
    parser.add_argument("--ablation", action="store_true",
                        help="also refine with the second start switched off (rows first_start)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    seeds = args.seeds or (3 if args.quick else 20)
    horizons = [int(h) for h in (args.horizons or ("10,20" if args.quick else "10,20,40")).split(",") if h.strip()]
    iterations = args.tree_iterations or (300 if args.quick else 2000)
    if seeds < 1 or not horizons or min(horizons) < 1 or iterations < 1:
        parser.error("--seeds, --horizons and --tree-iterations must be positive")
    logging.disable(logging.WARNING)

    rows = run(seeds, horizons, iterations, args.ablation)
    summary = summarise(rows)
    stem = "refine_quick" if args.quick else "refine"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    table = [[h, s["n"], s["tree_F"], f"{100 * s['accepted']:.0f} %",
              f"{100 * s['reduction_median']:.1f} % [{100 * s['reduction_q25']:.1f}, {100 * s['reduction_q75']:.1f}]",
              f"{100 * s['log_det_lower']:.0f} %", s["ipopt_median"], s["refine_median"], s["tree_median"],
              f"{100 * s['bound_reduction_median']:.1f} %", f"{100 * s['at_bound']:.0f} %"]
             for h, s in summary.items()]
    all_tree = [r for r in rows if r["method"] == "tree" and r["status"] == "success"]
    pooled = summarise([{**r, "horizon_nominal": 0} for r in rows if r["status"] == "success"]).get(0, {})
    f20 = summary.get(20, {}).get("ipopt_median", math.nan)

    def verdict(ok: bool) -> str:
        return "met" if ok else "NOT met"

    body = [
        f"{seeds} seeded instances per nominal horizon, tree planner {iterations} iterations (seed = instance "
        f"seed), refine defaults, one solver cache. {len(all_tree)} tree plans succeeded. Reduction = "
        "1 − J_returned / J_tree with J = Σ det Σ_i (paper's cost), median [quartiles]; Σ log det compared at the "
        "tree's horizon (refined candidate before dropping trailing waypoints). Times in seconds: IPOPT (all "
        "continuation stages), the whole refine call, the tree planner.",
        markdown_table(["F nominal", "n", "tree F (median)", "accepted", "J reduction", "Σ log det lower",
                        "IPOPT (s)", "refine (s)", "tree (s)", "1 − bound/F_tree", "at bound"], table),
    ]
    if pooled:
        body.append(
            f"All horizons: median reduction {100 * pooled['reduction_median']:.1f} % (target ≥ "
            f"{100 * TARGET_REDUCTION:.0f} %: {verdict(pooled['reduction_median'] >= TARGET_REDUCTION)}); "
            f"Σ log det lower on {100 * pooled['log_det_lower']:.0f} % (target ≥ {100 * TARGET_LOG_DET_SHARE:.0f} %: "
            f"{verdict(pooled['log_det_lower'] >= TARGET_LOG_DET_SHARE)}); IPOPT median at F = 20: "
            f"{f20:.3f} s (target ≤ {TARGET_IPOPT_F20_S} s: {verdict(f20 <= TARGET_IPOPT_F20_S)}); "
            f"refine/tree time ratio (medians) {pooled['refine_median'] / pooled['tree_median']:.2f}.")
    if args.ablation:
        first = summarise([r for r in rows if r["status"] == "success"], "first_start")
        first_pooled = summarise([{**r, "horizon_nominal": 0} for r in rows if r["status"] == "success"],
                                 "first_start").get(0, {})
        body.append("Same run, second start off (`horizon_reduction = false`): median J reduction " + ", ".join(
            f"F {h}: {100 * s['reduction_median']:.1f} % [{100 * s['reduction_q25']:.1f}, "
            f"{100 * s['reduction_q75']:.1f}], IPOPT {s['ipopt_median']:.3g} s" for h, s in first.items())
            + (f"; all horizons {100 * first_pooled['reduction_median']:.1f} %." if first_pooled else "."))
    header = run_header(("numpy", "scipy", "shapely", "casadi"))
    md_path = write_markdown(args.out_dir / f"{stem}.md", "Refinement of informative tree plans", header, body)
    sys.stdout.write(md_path.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
