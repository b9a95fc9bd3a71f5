"""LTL → Büchi translation and the symbolic controller's first plan: ``rip-opt bench ltl``, benchmarks/bench_ltl.py.

Families: sequencing-n ``F(a1 & F(a2 & … F an))`` (n = 2..6), coverage-n ``F a1 & … & F an``,
recurrence-n ``GF a1 & … & GF an``, pick-and-place-k ``∧_i F(grasp(mi) & F release(mi, li))``
(k = 1..4, action atoms, also planned by the SymbolicController: kind ``ltl_controller``) and
sequenced patrolling ``GF(a & F(b & F c))``.

One ``ltl`` trial translates one formula ``repeats`` times (median time) and checks the acceptance
of a lasso of random letters drawn from the seed (prefix ≤ 3, cycle ≤ 3).  The report gives per
instance the Büchi states and edges, the ltl2ba 1.3 state count where
docs/concepts/symbolic-controller.md#from-formula-to-automaton lists one and the
ratio, the median translation time and its ratio to the previous instance of the family, and the
controller construction time (translation + product + first plan) over the translation time.
Targets: pick-and-place-3 in ≤ 0.2 s with ≤ 40 states (ltl2ba), pick-and-place-4 in ≤ 2 s.

Scale study (kind ``ltl_scale``, :mod:`rip_opt.symbolic.scale`): pick-and-place-N, rotate-N and
mixed-N (with a safety part) for N = 2…20 (quick: 2, 4, 10, 20): seconds from the controller's
construction to its first action and peak memory traced by :mod:`tracemalloc` (Python allocations
of the construction, not the interpreter's resident size), on the ``auto`` path, and on the
explicit path for N = 2…5 (quick 2, 4) with the explicit/auto time ratio.  Targets: N = 10 ≤ 1 s and
≤ 300 MB, N = 20 ≤ 10 s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from rip_opt.sweep.errors import SweepError
from rip_opt.sweep.report import as_bool, as_float, markdown_table
from rip_opt.sweep.studies._base import (
    Row,
    Study,
    StudyOption,
    StudyPlan,
    StudyReport,
    StudySettings,
    median,
    median_time,
    ok_rows,
    take,
)
from rip_opt.sweep.trial import Measured, TrialConfig

LTL2BA_STATES = {
    "sequencing-2": 3, "sequencing-3": 4, "recurrence-2": 3, "coverage-3": 8, "pick-and-place-2": 12,
    "pick-and-place-3": 40, "pick-and-place-4": 132, "patrolling-3": 9,
}
"""Büchi state counts of ltl2ba 1.3 (docs/concepts/symbolic-controller.md#from-formula-to-automaton)."""
TARGET_SECONDS = {"pick-and-place-3": 0.2, "pick-and-place-4": 2.0}
PATROLLING = "GF(a & F(b & F c))"


def ltl_formula(family: str, size: int) -> str:
    """The benchmark formula families: sequencing, coverage, recurrence, pick-and-place, patrolling (size 3)."""
    if family == "sequencing":
        text = f"a{size}"
        for i in range(size - 1, 0, -1):
            text = f"a{i} & F({text})"
        return f"F({text})"
    if family == "coverage":
        return " & ".join(f"F a{i}" for i in range(1, size + 1))
    if family == "recurrence":
        return " & ".join(f"GF a{i}" for i in range(1, size + 1))
    if family == "pick-and-place":
        return " & ".join(f"F(grasp(m{i}) & F release(m{i}, l{i}))" for i in range(1, size + 1))
    if family == "patrolling" and size == 3:
        return PATROLLING
    raise SweepError(f"unknown LTL family {family!r} (size {size}); use sequencing, coverage, recurrence, "
                     "pick-and-place or patrolling (size 3)")


def ltl_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Translate the formula; check acceptance of a lasso of random letters (prefix ≤ 3, cycle ≤ 3)."""
    from rip_opt.symbolic import translate

    p = take(params, {"formula", "family", "size", "repeats"}, "ltl")
    formula = p.get("formula") or ltl_formula(str(p.get("family", "")), int(p.get("size", 0)))
    automaton, med, _ = median_time(lambda: translate(formula), int(p.get("repeats", 1)))
    rng = np.random.default_rng(seed)
    atoms = sorted(automaton.atoms)

    def letter() -> frozenset[str]:
        return frozenset(a for a in atoms if rng.random() < 0.5)

    prefix = [letter() for _ in range(int(rng.integers(0, 4)))]
    cycle = [letter() for _ in range(int(rng.integers(1, 4)))]
    return Measured(values={"formula": formula, "method": "translate", "states": automaton.n_states,
                            "edges": automaton.n_edges,
                            "lasso": " ".join("{" + ",".join(sorted(x)) + "}" for x in prefix) + " | "
                            + " ".join("{" + ",".join(sorted(x)) + "}" for x in cycle),
                            "lasso_accepted": bool(automaton.accepts(prefix, cycle))},
                    timings={"translate_s": med})


def controller_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Build the SymbolicController of pick-and-place-``size`` (translation, product, first plan)."""
    from rip_opt.symbolic import SymbolicController

    p = take(params, {"size", "repeats"}, "ltl_controller")
    size = int(p["size"])
    formula = ltl_formula("pick-and-place", size)
    objects = [f"m{i}" for i in range(1, size + 1)]
    regions = [f"l{i}" for i in range(1, size + 1)]
    controller, med, _ = median_time(lambda: SymbolicController(formula, objects, regions), int(p.get("repeats", 1)))
    return Measured(values={"formula": formula, "method": "controller_first_plan",
                            "plan_actions": len(controller.plan().prefix)},
                    timings={"controller_s": med})


def scale_trial(params: Mapping[str, Any], seed: int) -> Measured:
    """Time to the first action and peak memory of one scale-study task (:mod:`rip_opt.symbolic.scale`)."""
    from rip_opt.symbolic.scale import first_action_figures

    p = take(params, {"family", "size", "method"}, "ltl_scale")
    figures = first_action_figures(str(p["family"]), int(p["size"]), str(p.get("method", "auto")))
    seconds = figures.pop("first_action_s")
    return Measured(values=figures, timings={"first_action_s": seconds})


SCALE_TARGETS = {10: (1.0, 300.0), 20: (10.0, None)}
"""N → (first action [s], peak memory [MB]) targets of the scale study."""


def _scale_configs(quick: bool) -> list[TrialConfig]:
    from rip_opt.symbolic.scale import SCALE_FAMILIES

    sizes = (2, 4, 10, 20) if quick else tuple(range(2, 21))
    explicit = (2, 4) if quick else (2, 3, 4, 5)
    out = [TrialConfig.of("ltl_scale", f"{family}-{n}-auto", family=family, size=n, method="auto")
           for family in SCALE_FAMILIES for n in sizes]
    out += [TrialConfig.of("ltl_scale", f"{family}-{n}-explicit", family=family, size=n, method="explicit")
            for family in SCALE_FAMILIES for n in explicit]
    return out


def _scale_report(ok: Sequence[Row]) -> tuple[list[list[object]], bool]:
    mine = [r for r in ok if r["kind"] == "ltl_scale"]
    seconds = {cid: median(as_float(r["wall_first_action_s"]) for r in mine if r["config_id"] == cid)
               for cid in dict.fromkeys(r["config_id"] for r in mine)}
    table: list[list[object]] = []
    met = True
    for cid, t in seconds.items():
        row = next(r for r in mine if r["config_id"] == cid)
        family, size, method = cid.rsplit("-", 2)
        peak = as_float(row["peak_mb"])
        target = SCALE_TARGETS.get(int(size)) if method == "auto" else None
        good = target is None or (t <= target[0] and (target[1] is None or peak <= target[1]))
        met = met and good
        other = seconds.get(f"{family}-{size}-auto") if method == "explicit" else None
        wanted = "" if target is None else f"≤ {target[0]} s" + ("" if target[1] is None else f", ≤ {target[1]} MB")
        table.append([cid, row["method"], t, peak, row["plan_actions"], t / other if other else "", wanted,
                      "ok" if good else "missed target"])
    return table, met


def _instances(quick: bool) -> list[tuple[str, int]]:
    top = 4 if quick else 6
    return ([("sequencing", n) for n in range(2, top + 1)] + [("coverage", n) for n in range(2, top)]
            + [("recurrence", n) for n in range(2, top)] + [("pick-and-place", k) for k in range(1, 5)]
            + [("patrolling", 3)])


def plan(settings: StudySettings) -> StudyPlan:
    """Every instance of every family; the controller for each pick-and-place size."""
    repeats = int(settings.option("repeats", 3 if settings.quick else 9))
    if repeats < 1:
        raise SweepError(f"--repeats must be >= 1, got {repeats}")
    configs = [TrialConfig.of("ltl", f"{family}-{n}", family=family, size=n, repeats=repeats)
               for family, n in _instances(settings.quick)]
    configs += [TrialConfig.of("ltl_controller", f"pick-and-place-{k}", size=k, repeats=repeats) for k in range(1, 5)]
    configs += _scale_configs(settings.quick)
    return StudyPlan.product(configs, settings.seed_range(1, 5), f"Median of {repeats} repeats; each seed also "
                             "checks acceptance of one random lasso.")


def report(rows: Sequence[Row], settings: StudySettings) -> StudyReport:
    """States, edges, ltl2ba comparison, times and their ratios, targets."""
    ok = ok_rows(rows)
    table: list[list[object]] = []
    previous: dict[str, float] = {}
    translate_time: dict[str, float] = {}
    met = True
    for cid in dict.fromkeys(r["config_id"] for r in ok if r["kind"] == "ltl"):
        mine = [r for r in ok if r["kind"] == "ltl" and r["config_id"] == cid]
        family = cid.rsplit("-", 1)[0]
        seconds = median(as_float(r["wall_translate_s"]) for r in mine)
        translate_time[cid] = seconds
        states = int(mine[0]["states"])
        reference = LTL2BA_STATES.get(cid)
        target = TARGET_SECONDS.get(cid)
        good = (reference is None or states <= reference) and (target is None or seconds <= target)
        met = met and good
        table.append([cid, "translate", seconds, states, mine[0]["edges"], reference or "",
                      states / reference if reference else "",
                      seconds / previous[family] if family in previous else "", target or "",
                      f"{sum(as_bool(r['lasso_accepted']) for r in mine)}/{len(mine)}",
                      "ok" if good else "missed target"])
        previous[family] = seconds
    for cid in dict.fromkeys(r["config_id"] for r in ok if r["kind"] == "ltl_controller"):
        mine = [r for r in ok if r["kind"] == "ltl_controller" and r["config_id"] == cid]
        seconds = median(as_float(r["wall_controller_s"]) for r in mine)
        table.append([cid, "controller_first_plan", seconds, "", "", "", "",
                      seconds / translate_time[cid] if cid in translate_time else "", "", "",
                      f"plan of {mine[0]['plan_actions']} actions"])
    blocks: tuple[str, ...] = (
              markdown_table(["instance", "method", "median [s]", "states", "edges", "ltl2ba", "states/ltl2ba",
                              "time ratio", "target [s]", "random lassos accepted", "status"], table),
              "time ratio: translate rows = time / previous instance of the family; controller rows = "
              "controller construction (translation + product + first plan) / translation time.")
    scale, scale_met = _scale_report(ok)
    if scale:
        blocks += (markdown_table(["task", "method", "first action [s]", "peak memory [MB]", "plan actions",
                                   "explicit / auto time", "target", "status"], scale),
                   "Scale study: seconds from the controller's construction to its first action (median over "
                   "seeds) and peak memory traced during a second construction.")
    return StudyReport(blocks, met and scale_met and len(ok) == len(rows))


STUDY = Study(
    name="ltl", title="LTL → Büchi translation", kinds={"ltl": ltl_trial, "ltl_controller": controller_trial,
                                                             "ltl_scale": scale_trial},
    plan=plan, report=report, packages=("numpy", "networkx"),
    options=(StudyOption("repeats", int, "timing repeats (default 3 quick, 9 full)"),),
)

__all__ = ["LTL2BA_STATES", "STUDY", "ltl_formula"]
