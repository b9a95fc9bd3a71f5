"""The hard informative study (issues 11 and 18), shared by bench_planner.py and bench_soundness.py.

On the seeded instances of :mod:`rip_opt.informative.hard_instances` (noisy camera, ε far below one
reading, 1–3 objects, correlated priors, walls across the line of sight) it runs, in one process:

* ``default``: the planner with its default parameters (only ``ε`` set by the instance);
* ``strong``: 10× the iterations (4× and at most 40,000 nodes when quick), dominance only between
  coincident positions (``dominance_radius = 0``, where it is exact), no escalation (the cost-to-go
  pruning stays: it is exact branch and bound);

both followed by the refinement (``planner.refine``) when ``refine`` is on, and the certified lower
bound ``LB``: the plain bound, and the certificate the default plan carries (the planner tightens the
bound by the chord reach when the plain one leaves a gap above ``escalate_gap``); the gaps use the
larger of the two (both are valid for every path of the instance).  Per instance: the costs,
``J / LB`` (certified gap) of each plan, the default's cost over the best of both (refined when
refining), the time of the plain bound and of the tightened one.

``hard_study(quick)`` returns ``(rows, summary)``: long-format rows
``{benchmark, instance, setting, seed, metric, value}`` and a dict of medians and worst cases.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from rip_opt.informative import InformativeTreePlanner
from rip_opt.informative.hard_instances import hard_instance, refined_or_tree

__all__ = ["hard_study"]


def _row(instance: int, setting: str, metric: str, value: float) -> dict[str, Any]:
    return dict(benchmark="hard", instance=f"hard{instance}", setting=setting, seed=instance, metric=metric,
                value=float(value))


def hard_study(quick: bool, *, n_instances: int | None = None, refine: bool = True,
               strong_factor: int | None = None) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Run the study on ``n_instances`` (default 6 when ``quick``, else 24) instances (module docstring).

    ``strong_factor`` multiplies the default iterations for the strong run (default 10; 4 when ``quick``,
    where the strong run also stops at 40,000 nodes, so that the quick study takes seconds, not minutes).
    """
    count = n_instances if n_instances is not None else (6 if quick else 24)
    factor = strong_factor if strong_factor is not None else (4 if quick else 10)
    node_cap = 40_000 if quick else None
    rows: list[dict[str, Any]] = []
    gaps_tree, gaps_final, over_best, bound_times, tight_times = [], [], [], [], []
    missed = 0
    for seed in range(count):
        inst = hard_instance(seed)
        bound = inst.bound()
        tight = inst.bound(tighten=True)
        bound_times.append(bound.time)
        tight_times.append(tight.time)
        rows.append(_row(seed, "bound", "lower_bound", bound.value))
        rows.append(_row(seed, "bound", "min_horizon", float(bound.horizon if bound.horizon is not None else -1)))
        rows.append(_row(seed, "bound", "time_s", bound.time))
        rows.append(_row(seed, "bound", "tightened_lower_bound", tight.value))
        rows.append(_row(seed, "bound", "tightened_time_s", tight.time))
        rows.append(_row(seed, "instance", "n_objects", inst.n_objects))
        rows.append(_row(seed, "instance", "n_walls", inst.n_walls))
        strong = dataclasses.replace(inst.params, max_iterations=factor * inst.params.max_iterations,
                                     dominance_radius=0.0, escalation_rounds=0,
                                     max_nodes=node_cap if node_cap is not None else inst.params.max_nodes)
        finals: dict[str, float] = {}
        certificate = bound.value
        for label, params in (("default", inst.params), ("strong", strong)):
            planner = InformativeTreePlanner(inst.workspace, inst.camera, params, robot_radius=inst.robot_radius,
                                             object_radii=inst.object_radii)
            t0 = time.perf_counter()
            plan = planner.plan(inst.start, inst.belief, inst.target, seed=seed)
            tree_time = time.perf_counter() - t0
            tree_cost = plan.cost if plan.localised else math.inf
            final, refine_time = refined_or_tree(planner, plan, inst.belief) if refine else (plan, 0.0)
            final_cost = final.cost if final.localised else math.inf
            finals[label] = final_cost
            certificate = max(certificate, plan.lower_bound)
            rows += [_row(seed, label, "tree_cost", tree_cost), _row(seed, label, "final_cost", final_cost),
                     _row(seed, label, "tree_gap", tree_cost / certificate),
                     _row(seed, label, "final_gap", final_cost / certificate),
                     _row(seed, label, "certificate", certificate),
                     _row(seed, label, "horizon", plan.horizon), _row(seed, label, "iterations", plan.iterations),
                     _row(seed, label, "escalations", plan.escalations),
                     _row(seed, label, "tree_time_s", tree_time), _row(seed, label, "refine_time_s", refine_time),
                     _row(seed, label, "succeeded", float(plan.succeeded))]
            if label == "default":
                gaps_tree.append(tree_cost / certificate)
                gaps_final.append(final_cost / certificate)
        best = min(finals.values())
        ratio = finals["default"] / best if math.isfinite(best) else math.nan
        over_best.append(ratio)
        if not math.isfinite(finals["default"]) and math.isfinite(finals["strong"]):
            missed += 1
        rows.append(_row(seed, "default", "cost_over_best", ratio))
    summary = {
        "instances": float(count),
        "median_certified_gap_tree": float(np.median(gaps_tree)),
        "worst_certified_gap_tree": float(np.max(gaps_tree)),
        "median_certified_gap_final": float(np.median(gaps_final)),
        "worst_certified_gap_final": float(np.max(gaps_final)),
        "median_cost_over_best": float(np.nanmedian(over_best)),
        "worst_cost_over_best": float(np.nanmax(over_best)),
        "no_path_where_strong_found": float(missed),
        "median_bound_time_s": float(np.median(bound_times)),
        "worst_bound_time_s": float(np.max(bound_times)),
        "median_tightened_bound_time_s": float(np.median(tight_times)),
        "worst_tightened_bound_time_s": float(np.max(tight_times)),
    }
    return rows, summary
