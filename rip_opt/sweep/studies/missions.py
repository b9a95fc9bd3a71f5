"""Monte Carlo study of whole missions (issues 7 and 8): ``rip-opt bench missions``, benchmarks/bench_missions.py.

For every family (default: front, replan_occluded, replan_mean_shift, replan_invalid_waypoint,
rearrangement) and seed (default 200 seeds, so 1,000 missions), one ``mission`` trial runs
:func:`rip_opt.run_mission` on the seeded random variant of the family's scenario
(:func:`rip_opt.sweep.random_scenarios.random_scenario`:
2–4 random unknown obstacles, prior mean drawn from the prior), or on the built-in scenario itself
without ``random``.  Per family the report gives the success rate, actions, replans by condition,
Fix actions, minimum and median clearance, median path length, simulated and wall time, and the
fraction of grasps whose true object lay in the 3-σ ellipse; over all missions (issue 14) the
collisions (status ``collision`` or negative clearance recomputed from the trace with shapely,
:func:`rip_opt.sim.audit.trace_clearance`), false successes (:func:`rip_opt.sim.audit.is_false_success`),
trials that raised, and the worst recomputed clearance — targets 0, 0, 0.  ``quick``: two seeds of front with
a 0.5 s planner budget.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rip_opt.sweep.report import as_bool, as_float, markdown_table
from rip_opt.sweep.studies._base import (
    Row,
    Study,
    StudyOption,
    StudyPlan,
    StudyReport,
    StudySettings,
    median,
    ok_rows,
    take,
)
from rip_opt.sweep.trial import Measured, TrialConfig

MISSION_FAMILIES = ("front", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint", "rearrangement")
REPLAN_CONDITIONS = ("uncertainty", "mean_shift", "invalid_waypoint")


def mission_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One mission; with ``random`` the scenario is the seeded random variant of ``scenario``."""
    from rip_opt.agent.agent import STOPPED_COMPUTE
    from rip_opt.sim.audit import is_false_success, trace_clearance
    from rip_opt.sim.mission import run_mission
    from rip_opt.sweep.random_scenarios import random_scenario
    from rip_opt.world import load_scenario

    p = take(params, {"scenario", "random", "overrides", "randomisation"}, "mission")
    name = str(p.get("scenario", "front"))
    randomisation = dict(p.get("randomisation", {}))
    scenario = random_scenario(name, seed, **randomisation) if p.get("random") else load_scenario(name)
    result = run_mission(scenario, seed=seed, **dict(p.get("overrides", {})))
    grasps = [a for a in result.actions if a.kind == "grasp" and a.success]
    in_ellipse = [a.truth_in_3sigma for a in grasps if a.truth_in_3sigma is not None]
    counts = {c: sum(1 for r in result.replans if r.condition == c) for c in REPLAN_CONDITIONS}
    clearance = trace_clearance(scenario, result)
    status = str(getattr(result.status, "value", result.status))
    latency = result.latency
    return Measured(values={"scenario": result.scenario, "success": bool(result.success),
                            "mission_status": str(getattr(result.status, "value", result.status)),
                            "reason": result.reason, "actions": len(result.actions),
                            "failed_actions": sum(not a.success for a in result.actions),
                            "grasps": len(grasps), "replans": len(result.replans),
                            **{f"replans_{c}": n for c, n in counts.items()},
                            "fix_actions": sum(1 for a in result.actions if a.fix),
                            "grasps_in_3sigma": sum(bool(x) for x in in_ellipse),
                            "grasps_checked": len(in_ellipse),
                            "min_clearance": float(result.min_clearance_overall),
                            "path_length": float(result.path_length), "sim_time": float(result.sim_time),
                            "filter_interventions": int(result.filter_interventions),
                            "collision": bool(status == "collision" or clearance < 0.0),
                            "false_success": bool(is_false_success(scenario, result)),
                            "trace_clearance": float(clearance), "brakes": len(result.brakes),
                            "pauses": sum(1 for p in result.pauses if p.what != STOPPED_COMPUTE)},
                    # the agent's compute is wall clock: timings (wall_* columns), not values
                    timings={"mission_s": float(result.wall_time),
                             "period_p50_s": latency.p50 if latency else math.nan,
                             "period_p99_s": latency.p99 if latency else math.nan,
                             "period_max_s": latency.max if latency else math.nan,
                             "pause_s": float(sum(p.duration for p in result.pauses))})


def _scenario_names() -> tuple[str, ...]:
    """The names a family can have besides a ``.toml`` path: the built-in scenarios."""
    from rip_opt.world import builtin_scenarios

    return tuple(builtin_scenarios())


def plan(settings: StudySettings) -> StudyPlan:
    """One random-variant config per family."""
    families = settings.options.get("families")
    if isinstance(families, str):
        families = [f.strip() for f in families.split(",") if f.strip()]
    if settings.quick:
        chosen = tuple(families or ("front",))
        overrides: dict[str, Any] = {"planner": {"time_budget": 0.5}}
    else:
        chosen = tuple(families or MISSION_FAMILIES)
        overrides = {}
    configs = [TrialConfig.of("mission", f"{f}/random", scenario=f, random=True, overrides=overrides)
               for f in chosen]
    seeds = settings.seed_range(2, 200)
    return StudyPlan.product(configs, seeds, f"{len(seeds)} seeds per family; each seed is a random variant of the "
                             f"family's scenario (random unknown obstacles, prior mean drawn from the prior). "
                             f"Overrides: {overrides or 'none'}.")


def mission_stats(rows: Sequence[Row]) -> list[list[object]]:
    """Per family: n, success rate, mean replans (total and per condition), Fix actions, clearance, …"""
    table: list[list[object]] = []
    for cid in dict.fromkeys(r["config_id"] for r in rows):
        mine = [r for r in rows if r["config_id"] == cid]
        ran = ok_rows(mine)
        if not ran:
            table.append([cid, len(mine), *[math.nan] * 14, f"{len(mine)} trial errors"])
            continue

        def mean(col: str, data: Sequence[Row] = ran) -> float:
            return float(np.mean([as_float(r[col]) for r in data]))

        checked = sum(int(r["grasps_checked"]) for r in ran)
        reasons = Counter(r["mission_status"] for r in ran if not as_bool(r["success"]))
        table.append([
            cid, len(mine), float(np.mean([as_bool(r["success"]) for r in ran])), mean("actions"), mean("replans"),
            mean("replans_uncertainty"), mean("replans_mean_shift"), mean("replans_invalid_waypoint"),
            mean("fix_actions"), min(as_float(r["min_clearance"]) for r in ran),
            median(as_float(r["min_clearance"]) for r in ran), median(as_float(r["path_length"]) for r in ran),
            median(as_float(r["sim_time"]) for r in ran), median(as_float(r["wall_mission_s"]) for r in ran),
            sum(int(r["grasps_in_3sigma"]) for r in ran) / checked if checked else math.nan,
            ", ".join(f"{k}: {v}" for k, v in reasons.most_common()) + (
                f"; trial errors: {len(mine) - len(ran)}" if len(ran) < len(mine) else ""),
        ])
    return table


MISSION_COLUMNS = ("family", "n", "success rate", "actions", "replans", "(i) uncertainty", "(ii) mean shift",
                   "(iii) invalid waypoint", "Fix actions", "min clearance", "median clearance",
                   "median path (m)", "median sim time (s)", "median wall (s)", "grasps in 3σ", "failures")


def safety_line(rows: Sequence[Row]) -> tuple[str, bool]:
    """Issue 14's figures: collisions, false successes, trials that raised, worst clearance from the trace."""
    ran = ok_rows(rows)
    collisions = sum(as_bool(r.get("collision", "False")) for r in ran)
    false = sum(as_bool(r.get("false_success", "False")) for r in ran)
    raised = len(rows) - len(ran)
    worst = min((as_float(r["trace_clearance"]) for r in ran if r.get("trace_clearance", "") != ""),
                default=math.nan)
    ok = collisions == 0 and false == 0 and raised == 0
    return (f"Over {len(rows)} missions: collisions {collisions} (target 0), false successes {false} (target 0), "
            f"trials that raised {raised} (target 0), worst clearance recomputed from the traces {worst:.4f} m — "
            f"{'met' if ok else 'NOT met'}."), ok


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """The per-family table and the safety line."""
    line, ok = safety_line(rows)
    return StudyReport(("Means per mission unless marked median; clearance in m; 'grasps in 3σ' = fraction of "
                        "successful grasps whose true object lay in the belief's 3-σ ellipse.",
                        markdown_table(list(MISSION_COLUMNS), mission_stats(rows)), line), targets_met=ok)


STUDY = Study(
    name="missions", title="Monte Carlo missions", kinds={"mission": mission_trial}, plan=plan, report=report,
    packages=("numpy", "scipy", "casadi", "cvxpy", "clarabel", "shapely", "networkx"),
    options=(StudyOption("families", str, "comma-separated base scenarios (default front and the replan ones)",
                         names=_scenario_names, file_suffix=".toml", item="family"),),
)

__all__ = ["MISSION_COLUMNS", "MISSION_FAMILIES", "STUDY", "mission_stats"]
