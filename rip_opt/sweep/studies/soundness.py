"""Soundness of whole missions on users' own tasks (issue 11): ``rip-opt bench soundness``,
benchmarks/bench_soundness.py.

Each trial is a seeded random mission with a random task (:func:`rip_opt.sweep.random_tasks
.soundness_mission`: a random variant of a family's scenario, a second object in the one-object
families — half the time lying in the region another object must enter — and a task drawn from
sequencing, disjunction, ordering, ``G !grasp(o)`` and ``G !release(o, r)`` templates).  A run is a
*false success* when it reports success but the independent lasso semantics reject its executed word
(:func:`rip_opt.sim.audit.task_accepts`: ``w · ∅^ω``, or ``u · c^ω`` for a recurrence) or its
trace has negative clearance (:func:`rip_opt.sim.audit.trace_clearance`); *infeasible with reason*
when it ends ``infeasible`` with the failed actions' typed causes; *unexpected* when it ends in any
other failed status (timeout, aborted, collision, error, word_rejected).  The hard families of
:mod:`rip_opt.sweep.hard_worlds` (a movable object in the only doorway or corridor, a region barely larger than
the object, a robot near the plausibility limits, a movable object in the door that only the range scan
finds) have tasks feasible by construction: each run that fails there is a *failure on a feasible task*,
reported by cause.  Targets: 0 false successes, 0 failures on feasible tasks.  Full: 40 seeds × 10
families = 400 missions (200 of them on the five hard families, also run alone by
benchmarks/bench_hard_families.py); ``quick``: 2 seeds of front and of doorway.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from rip_opt.sweep.report import as_bool, as_float, markdown_table
from rip_opt.sweep.studies._base import Row, Study, StudyPlan, StudyReport, StudySettings, ok_rows, take, verdict
from rip_opt.sweep.trial import Measured, TrialConfig

UNEXPECTED = ("timeout", "aborted", "collision", "error", "word_rejected", "invalid_task", "invalid_scenario")


def soundness_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """One random mission with a random task, judged by the independent checks (module docstring)."""
    from rip_opt.sim.audit import task_accepts, trace_clearance
    from rip_opt.sim.mission import run_mission
    from rip_opt.sweep.hard_worlds import HARD_FAMILIES, hard_mission
    from rip_opt.sweep.random_tasks import soundness_mission

    p = take(params, {"family", "overrides"}, "soundness")
    family = str(p.get("family", "front"))
    feasible = family in HARD_FAMILIES
    if feasible:  # a world where the task is feasible by construction (rip_opt.sweep.hard_worlds)
        scenario, template, m2_in_region = hard_mission(family, seed), "feasible", False
    else:
        mission = soundness_mission(family, seed)
        scenario, template, m2_in_region = mission.scenario, mission.template, mission.m2_in_region
    result = run_mission(scenario, seed=seed, **dict(p.get("overrides", {})))
    accepted = task_accepts(scenario.task, result.letters)
    clearance = trace_clearance(scenario, result)
    status = str(getattr(result.status, "value", result.status))
    return Measured(values={
        "task": scenario.task, "template": template, "m2_in_region": m2_in_region, "feasible": feasible,
        "failed_feasible": bool(feasible and not result.success),
        "failure_cause": "" if result.success else (str(result.causes[-1]) if result.causes else status),
        "success": bool(result.success), "mission_status": status, "reason": result.reason,
        "word": " ".join(str(w) for w in result.word), "word_accepted": bool(accepted),
        "false_success": bool(result.success and (not accepted or clearance < 0.0)),
        "infeasible_with_reason": bool(status == "infeasible" and bool(result.reason)),
        "unexpected": status in UNEXPECTED, "causes": ",".join(str(c) for c in result.causes),
        "trace_clearance": float(clearance), "fix_actions": sum(1 for a in result.actions if a.fix)},
        timings={"mission_s": float(result.wall_time)})


FAMILIES = ("front", "replan_occluded", "replan_mean_shift", "replan_invalid_waypoint", "rearrangement",
            "doorway", "corridor", "tiny_region", "near_limits", "hidden_blocker")


def plan(settings: StudySettings) -> StudyPlan:
    """One config per family (quick: front only)."""
    chosen = ("front", "doorway") if settings.quick else FAMILIES
    configs = [TrialConfig.of("soundness", f"{f}/random-task", family=f) for f in chosen]
    seeds = settings.seed_range(2, 40)
    return StudyPlan.product(configs, seeds, f"{len(seeds)} seeds per family, each a random scenario variant with "
                             "a random task (module docstring of rip_opt.sweep.studies.soundness).")


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """Per family and in all: missions, successes, false successes, infeasible with reason, unexpected."""
    ran = ok_rows(rows)
    table: list[list[object]] = []
    groups = [*dict.fromkeys(r["config_id"] for r in ran), "all"]
    for cid in groups:
        mine = ran if cid == "all" else [r for r in ran if r["config_id"] == cid]
        if not mine:
            continue
        statuses = Counter(r["mission_status"] for r in mine if r["mission_status"] != "success")
        table.append([cid, len(mine), sum(as_bool(r["success"]) for r in mine),
                      sum(as_bool(r["false_success"]) for r in mine),
                      sum(as_bool(r["infeasible_with_reason"]) for r in mine),
                      sum(as_bool(r["unexpected"]) for r in mine),
                      min(as_float(r["trace_clearance"]) for r in mine),
                      ", ".join(f"{k}: {v}" for k, v in statuses.most_common())])
    false = sum(as_bool(r["false_success"]) for r in ran)
    raised = len(rows) - len(ran)
    feasible = [r for r in ran if as_bool(r.get("feasible", "False"))]
    failed = [r for r in feasible if as_bool(r["failed_feasible"])]
    causes = Counter(r["failure_cause"] for r in failed)
    met = false == 0 and raised == 0
    blocks = (markdown_table(["family", "missions", "successes", "false successes", "infeasible with reason",
                              "unexpected failures", "worst trace clearance (m)", "failed statuses"], table),
              f"False successes: {false} (target 0) {verdict(false == 0)}; trials that raised: {raised} "
              f"{verdict(raised == 0)}.  (The informative half of issue 11, the hard planner instances, is appended "
              "by benchmarks/bench_soundness.py from benchmarks/_hard_informative.py.)",
              f"Failures on feasible tasks (the hard families, feasible by construction): {len(failed)} of "
              f"{len(feasible)} (target 0) {verdict(not failed)}"
              + (": by cause " + ", ".join(f"{k}: {v}" for k, v in causes.most_common()) if failed else "") + ".")
    return StudyReport(blocks, targets_met=met)


STUDY = Study(
    name="soundness", title="Sound execution on random tasks", kinds={"soundness": soundness_trial}, plan=plan,
    report=report, packages=("numpy", "scipy", "casadi", "cvxpy", "clarabel", "shapely", "networkx"),
)

__all__ = ["STUDY"]
