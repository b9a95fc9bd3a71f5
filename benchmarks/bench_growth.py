"""How the compute grows (issue 30): the reactive controller step and whole missions against the number of
sensed polygons and of objects, and the informative planner's first plan against the number of obstacles.

Worlds are seeded and of one density (:func:`~rip_opt.reactive.random_worlds.world_at_density`: 25 m² per
polygon, a wall on the boundary counted among the ``n`` polygons, no unknown convex obstacles), as
bench_control_period's missions; the ``j``-th world of count ``n`` has seed ``seed + n + 1000 j``.

- **polygons** (default 10, 50, 100). *Step*: ``ReactiveController.step`` at ``--poses`` random free poses of
  the first world, every polygon mapped, the map fixed (built by one step before the clock: the period in
  which nothing new is recognised), each towards a goal up to 3 m away; ``--rounds`` rounds over every count
  of both series in turn (the same poses each round), and per count the round of the lowest median is
  reported (the one least disturbed by other load on the machine): its median and p99 of the wall clock
  (this thread's CPU time too; every round in the runs CSV).  *Mission*: :func:`rip_opt.run_mission` in each
  of ``--missions`` worlds (the counts in turn), half the polygons known and half unknown familiar ones
  recognised on the way; grasp ``m1`` at the world's goal (prior mean 0.25 m off) and release it in a 1 m
  square around the start.  Reported: the wall time per simulated second (``wall_time / sim_time``, median
  over the missions), the same on this thread's CPU time, and the wall time outside the declared pauses (the
  robot stopped while the agent plans) per simulated second.
- **objects** (default 1, 5, 20) in the worlds of ``--object-polygons`` polygons (default 10): ``m1`` at the
  goal as above and ``k − 1`` more objects at seeded free points (more than 1.05 m from every polygon, 1.25 m
  between centres, 1.55 m from the start and the goal; one draw per world, the first ``k − 1`` taken), each
  prior mean off the true position by N(0, 0.15² I), prior covariance 0.1 I.  The task stays grasp ``m1`` and
  release it at home: the other objects are obstacles in the way (the planner's and the routes' estimated
  disks, bodies in the world).  *Step* as above with all ``k`` objects as movable disks of the sensed world
  (one barrier each; in a mission only those the scan hits) and the poses off them; *mission* as above.
- **planner** (default 10, 50, 100 obstacles): the first plan — ``InformativeTreePlanner.for_scenario`` with
  ``stop_at_first`` and its ``plan`` for ``m1`` from the start, the two timed together (set-up included) — in
  each of ``--plans`` worlds of count ``n`` with every polygon known; ``m1``'s prior mean at a seeded free
  point 5–7 m from the start, so the way to it does not lengthen with the workspace as the goal's does.  One
  untimed plan first (imports, caches).  Median and max; the plan's own clock (``plan.time``) in the CSV.

A mission or plan that does not succeed keeps its status in the runs CSV and counts in the table's ``ok``
column, and is left out of the medians (a count with none has no value).  The log-log slope of a series is
the least-squares fit of log t on log n over the counts that have a value.  Target: controller step ≤ 1 ms
at 100 sensed polygons.

Writes ``growth[_quick].csv`` (a row per series and count), ``growth[_quick]_runs.csv`` (a row per timed
step, mission and plan), ``.md`` and the log-log figure ``.png`` into ``--out-dir``.

    python benchmarks/bench_growth.py [--quick] [--polygons 10,50,100] [--objects 1,5,20]
        [--obstacles 10,50,100] [--object-polygons N] [--poses N] [--rounds R] [--missions K] [--plans K]
        [--seed S] [--out-dir D]
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from shapely.geometry import Point

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _density import OBJECT_RADIUS, free_poses, mission_scenario, now, since, step_times
from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt import run_mission
from rip_opt.belief import Belief
from rip_opt.informative import InformativeTreePlanner
from rip_opt.reactive import SensedWorld
from rip_opt.reactive.random_worlds import RandomWorld, world_at_density
from rip_opt.world.scenario import Scenario, loads_scenario

TARGET_POLYGONS = 100
TARGET_STEP_S = 1e-3
SERIES = {"polygons": "sensed polygons", "objects": "objects", "planner": "obstacles"}
RUN_COLUMNS = ["series", "n", "kind", "world_seed", "round", "index", "status", "time_s", "cpu_s", "sim_s", "pause_s",
               "plan_s"]
COLUMNS = ["series", "n", "step_median_ms", "step_p99_ms", "step_cpu_median_ms", "step_cpu_p99_ms", "missions",
           "missions_ok", "wall_per_sim_ms", "cpu_per_sim_ms", "moving_wall_per_sim_ms", "plans", "plans_ok",
           "first_plan_median_ms", "first_plan_max_ms", "plan_clock_median_ms"]
SLOPES = {"step_median_ms": "step median", "step_p99_ms": "step p99",
          "wall_per_sim_ms": "mission wall per simulated s", "cpu_per_sim_ms": "mission CPU per simulated s",
          "moving_wall_per_sim_ms": "mission wall outside pauses per simulated s",
          "first_plan_median_ms": "first plan median"}


def world(seed: int, n: int, j: int) -> tuple[int, RandomWorld]:
    """The seed and the ``j``-th world of ``n`` polygons, the wall included (module docstring)."""
    wseed = seed + n + 1000 * j
    return wseed, world_at_density(wseed, n - 1, n_convex=0)


def other_objects(w: RandomWorld, count: int, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(position, prior mean)`` of ``count`` objects besides ``m1`` at the goal (module docstring)."""
    keep_off = [Point(w.start).buffer(0.5), Point(w.goal).buffer(0.5)]
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(count):
        (pose,) = free_poses(w, 1.0, 1, rng, keep_off)
        keep_off.append(Point(pose[:2]).buffer(OBJECT_RADIUS))
        out.append((pose[:2], pose[:2] + rng.normal(0.0, 0.15, 2)))
    return out


def _run(series: str, n: int, kind: str, wseed: int, index: int, **values: object) -> dict:
    return {"series": series, "n": n, "kind": kind, "world_seed": wseed, "index": index, **values}


@dataclasses.dataclass(frozen=True)
class Case:
    """One world of a series' count: the ``j``-th of ``n`` (polygons or objects), movable disks for the step."""

    series: str
    n: int
    j: int
    seed: int
    world: RandomWorld
    scenario: str
    disks: np.ndarray | None = None


def polygon_cases(counts: Sequence[int], missions: int, seed: int) -> list[Case]:
    out = []
    for j in range(missions):
        for n in counts:
            wseed, w = world(seed, n, j)
            out.append(Case("polygons", n, j, wseed, w, mission_scenario(w, f"polygons_{n}_{wseed}")))
    return out


def object_cases(counts: Sequence[int], polygons: int, missions: int, seed: int) -> list[Case]:
    out = []
    for j in range(missions):
        wseed, w = world(seed, polygons, j)
        placed = other_objects(w, max(counts) - 1, np.random.default_rng([wseed, 1]))
        for k in counts:
            others = placed[:k - 1]
            out.append(Case("objects", k, j, wseed, w, mission_scenario(w, f"objects_{k}_{wseed}", others),
                            np.array([w.goal, *(p for p, _ in others)])))
    return out


def step_series(cases: Sequence[Case], poses: int, rounds: int) -> list[dict]:
    """The timed steps (module docstring) in the first world of every case, ``rounds`` times over all of them
    (the same poses each round), so that the load of the machine falls on every count alike."""
    rows: list[dict] = []
    for r in range(rounds):
        for case in (c for c in cases if c.j == 0):
            w, sensed, extra = case.world, SensedWorld(mapped_polygons=case.world.familiar), []
            if case.disks is not None:
                sensed = SensedWorld(mapped_polygons=w.familiar, movable_centers=case.disks,
                                     movable_radii=np.full(len(case.disks), OBJECT_RADIUS))
                extra = [Point(c).buffer(OBJECT_RADIUS) for c in case.disks]
            times = step_times(w, sensed, poses, np.random.default_rng([case.seed, case.n]), extra)
            rows += [_run(case.series, case.n, "step", case.seed, k, round=r, status="success", **t)
                     for k, t in enumerate(times)]
    return rows


def mission_series(cases: Sequence[Case]) -> list[dict]:
    """A mission per case (module docstring)."""
    rows = []
    for case in cases:
        t0 = now()
        result = run_mission(loads_scenario(case.scenario), seed=case.seed)
        rows.append(_run(case.series, case.n, "mission", case.seed, 0, status=result.status.value,
                         time_s=result.wall_time, cpu_s=since(t0)["cpu_s"], sim_s=result.sim_time,
                         pause_s=sum(p.duration for p in result.pauses)))
    return rows


def first_plan(scenario: Scenario, seed: int) -> tuple[str, dict[str, float], float]:
    """Status, time (:func:`since`, set-up included) and the plan's own clock of the first plan for ``m1``."""
    t0 = now()
    planner = InformativeTreePlanner.for_scenario(scenario, dataclasses.replace(scenario.planner, stop_at_first=True))
    plan = planner.plan(scenario.robot.start_pose, Belief.from_scenario(scenario), "m1", seed=seed)
    return plan.status.value, since(t0), float(plan.time)


def planner_series(counts: Sequence[int], plans: int, seed: int) -> list[dict]:
    rows: list[dict] = []
    for j in range(plans):
        for n in counts:
            wseed, w = world(seed, n, j)
            rng = np.random.default_rng([wseed, 2])
            while True:
                (pose,) = free_poses(w, 1.0, 1, rng)
                if 5.0 <= float(np.linalg.norm(pose[:2] - w.start)) <= 7.0:
                    break
            target = (pose[:2], pose[:2] + rng.normal(0.0, 0.15, 2))
            scenario = loads_scenario(mission_scenario(w, f"planner_{n}_{wseed}", target=target, all_known=True))
            if not rows:
                first_plan(scenario, wseed)  # untimed: imports and caches
            status, timed, clock = first_plan(scenario, wseed)
            rows.append(_run("planner", n, "plan", wseed, 0, status=status, plan_s=clock, **timed))
    return rows


def loglog_slope(ns: Sequence[float], ts: Sequence[float]) -> float:
    """Least-squares slope of log t on log n over the finite positive pairs (NaN with fewer than two)."""
    pairs = [(n, t) for n, t in zip(ns, ts, strict=True) if n > 0 and np.isfinite(t) and t > 0]
    if len({n for n, _ in pairs}) < 2:
        return float("nan")
    x, y = np.log([n for n, _ in pairs]), np.log([t for _, t in pairs])
    return float(np.polyfit(x, y, 1)[0])


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else float("nan")


def summary(runs: Sequence[dict], series: str, counts: Sequence[int]) -> list[dict]:
    """A row per count of ``series`` (:data:`COLUMNS`): medians over the runs that succeeded."""
    out = []
    for n in counts:
        mine = [r for r in runs if r["series"] == series and r["n"] == n]

        def of(kind: str, mine: list[dict] = mine) -> tuple[list[dict], list[dict]]:
            done = [r for r in mine if r["kind"] == kind]
            return done, [r for r in done if r["status"] == "success"]

        timed, _ = of("step")
        rounds = {r["round"] for r in timed}
        steps = min(([r for r in timed if r["round"] == k] for k in rounds),
                    key=lambda sel: float(np.median([r["time_s"] for r in sel])), default=[])
        missions, ok = of("mission")
        plans, planned = of("plan")
        step = np.array([r["time_s"] for r in steps]) * 1e3
        cpu = [1e3 * r["cpu_s"] for r in steps]
        first = [1e3 * r["time_s"] for r in planned]
        out.append({
            "series": series, "n": n,
            "step_median_ms": _median(step), "step_p99_ms": float(np.percentile(step, 99)) if len(step) else np.nan,
            "step_cpu_median_ms": _median(cpu), "step_cpu_p99_ms": float(np.percentile(cpu, 99)) if cpu else np.nan,
            "missions": len(missions), "missions_ok": len(ok),
            "wall_per_sim_ms": _median([1e3 * r["time_s"] / r["sim_s"] for r in ok]),
            "cpu_per_sim_ms": _median([1e3 * r["cpu_s"] / r["sim_s"] for r in ok]),
            "moving_wall_per_sim_ms": _median([1e3 * (r["time_s"] - r["pause_s"]) / r["sim_s"] for r in ok]),
            "plans": len(plans), "plans_ok": len(planned), "first_plan_median_ms": _median(first),
            "first_plan_max_ms": max(first, default=float("nan")),
            "plan_clock_median_ms": _median([1e3 * r["plan_s"] for r in planned])})
    return out


def slopes(table: Sequence[dict]) -> dict[tuple[str, str], float]:
    """``(series, column) →`` log-log slope for the columns of :data:`SLOPES` that the series measures."""
    out = {}
    for series in SERIES:
        mine = [r for r in table if r["series"] == series]
        for column in SLOPES:
            values = [float(r[column]) for r in mine]
            if mine and any(np.isfinite(values)):
                out[(series, column)] = loglog_slope([r["n"] for r in mine], values)
    return out


def _figure(path: Path, table: Sequence[dict], fitted: dict[tuple[str, str], float]) -> Path:
    fig, axes = plt.subplots(1, 3, figsize=(16.0, 5.2))
    for ax, (series, label) in zip(axes, SERIES.items(), strict=True):
        mine = [r for r in table if r["series"] == series]
        for column, name in SLOPES.items():
            if (series, column) not in fitted:
                continue
            pts = [(r["n"], r[column]) for r in mine if np.isfinite(r[column])]
            ax.plot(*zip(*pts, strict=True), marker="o", label=f"{name} (slope {fitted[(series, column)]:.2f})")
        if series != "planner":
            ax.axhline(TARGET_STEP_S * 1e3, color="grey", linestyle="--", linewidth=0.8)
            ax.text(mine[0]["n"] if mine else 1, TARGET_STEP_S * 1e3 * 1.08, "1 ms (step target)", fontsize=7,
                    color="grey")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("first plan (ms)" if series == "planner"
                      else "step (ms); mission: wall ms per simulated s")
        ax.set_title(f"Growth with the {label}")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _body(table: Sequence[dict], fitted: dict[tuple[str, str], float], args: argparse.Namespace) -> list[str]:
    def cells(series: str, columns: Sequence[str]) -> list[list[object]]:
        return [[r[c] for c in columns] for r in table if r["series"] == series]

    mission_cols = ["n", "step_median_ms", "step_p99_ms", "step_cpu_median_ms", "step_cpu_p99_ms", "missions_ok",
                    "missions",
                    "wall_per_sim_ms", "cpu_per_sim_ms", "moving_wall_per_sim_ms"]
    mission_head = ["step median (ms)", "step p99 (ms)", "step CPU median (ms)", "step CPU p99 (ms)", "missions ok",
                    "missions",
                    "wall per sim s (ms)", "CPU per sim s (ms)", "wall outside pauses per sim s (ms)"]
    body = [
        f"Seed {args.seed}; {args.poses} controller steps per count at random free poses (map fixed), "
        f"{args.rounds} round(s) over the counts, the round of the lowest median reported; "
        f"{args.missions} mission(s) per count; {args.plans} first plan(s) per count. Times are wall clock "
        "unless marked CPU (this thread); mission figures are medians over the missions that succeeded.",
        "## Sensed polygons (all mapped for the step; half known, half recognised in the mission)",
        markdown_table(["polygons", *mission_head], cells("polygons", mission_cols)),
        f"## Objects ({args.object_polygons} polygons; grasp m1, the others obstacles; movable disks for the step)",
        markdown_table(["objects", *mission_head], cells("objects", mission_cols)),
        "## Planner: first plan (stop_at_first, set-up included; all polygons known, m1 5–7 m away)",
        markdown_table(["obstacles", "plans ok", "plans", "first plan median (ms)", "first plan max (ms)",
                        "plan's own clock median (ms)"],
                       cells("planner", ["n", "plans_ok", "plans", "first_plan_median_ms", "first_plan_max_ms",
                                         "plan_clock_median_ms"])),
        "## Log-log slopes (least squares of log t on log n; 1 = linear)",
        markdown_table(["series", "quantity", "slope"],
                       [[SERIES[s], SLOPES[c], v] for (s, c), v in fitted.items()]),
    ]
    at = [r for r in table if r["series"] == "polygons" and r["n"] == TARGET_POLYGONS]
    if at:
        limit = TARGET_STEP_S * 1e3
        parts = [f"{label} {at[0][column]:.3f} ms ({'met' if at[0][column] <= limit else 'NOT met'})"
                 for label, column in (("median", "step_median_ms"), ("p99", "step_p99_ms"),
                                       ("CPU median", "step_cpu_median_ms"), ("CPU p99", "step_cpu_p99_ms"))]
        body.append(f"Target at {TARGET_POLYGONS} sensed polygons: controller step ≤ {limit:.0f} ms — "
                    + ", ".join(parts) + " (the wall clock also counts the time other processes held the core; "
                    "this thread's CPU time does not).")
    failed = [f"{SERIES[r['series']]} {r['n']}" for r in table
              if r["missions_ok"] < r["missions"] or r["plans_ok"] < r["plans"]]
    if failed:
        body.append("Runs that did not succeed (status in the runs CSV, left out of the medians): "
                    + ", ".join(failed) + ".")
    return body


def _counts(text: str | None, quick: str, full: str, quick_mode: bool) -> list[int]:
    return [int(c) for c in (text or (quick if quick_mode else full)).split(",") if c.strip()]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 and 50 polygons and obstacles, 1 and 5 objects")
    parser.add_argument("--polygons", type=str, default=None, help="sensed polygon counts (default 10,50,100)")
    parser.add_argument("--objects", type=str, default=None, help="object counts (default 1,5,20)")
    parser.add_argument("--obstacles", type=str, default=None, help="planner obstacle counts (default 10,50,100)")
    parser.add_argument("--object-polygons", type=int, default=10, help="polygons of the objects' worlds")
    parser.add_argument("--poses", type=int, default=None, help="controller steps per count (default 300)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds of the steps (default 3)")
    parser.add_argument("--missions", type=int, default=None, help="missions per count (default 3)")
    parser.add_argument("--plans", type=int, default=None, help="first plans per count (default 5)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    polygons = _counts(args.polygons, "10,50", "10,50,100", args.quick)
    objects = _counts(args.objects, "1,5", "1,5,20", args.quick)
    obstacles = _counts(args.obstacles, "10,50", "10,50,100", args.quick)
    args.poses = args.poses if args.poses is not None else (30 if args.quick else 300)
    args.rounds = args.rounds if args.rounds is not None else (2 if args.quick else 3)
    args.missions = args.missions if args.missions is not None else (1 if args.quick else 3)
    args.plans = args.plans if args.plans is not None else (3 if args.quick else 5)
    if (min(args.poses, args.rounds, args.missions, args.plans) < 1 or not (polygons and objects and obstacles)
            or min(*polygons, *objects, *obstacles, args.object_polygons) < 1
            or max(*polygons, *obstacles) > 100):
        parser.error("--poses, --rounds, --missions and --plans must be >= 1; the counts positive integers, at "
                     "most 100 polygons and obstacles (a scenario holds 100 known ones)")
    logging.disable(logging.WARNING)
    t0 = now()
    cases = [*polygon_cases(polygons, args.missions, args.seed),
             *object_cases(objects, args.object_polygons, args.missions, args.seed)]
    runs = [*planner_series(obstacles, args.plans, args.seed), *step_series(cases, args.poses, args.rounds),
            *mission_series(cases)]
    table = [*summary(runs, "planner", obstacles), *summary(runs, "polygons", polygons),
             *summary(runs, "objects", objects)]
    fitted = slopes(table)
    stem = "growth_quick" if args.quick else "growth"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", table, COLUMNS)
    runs_path = write_csv(args.out_dir / f"{stem}_runs.csv", runs, RUN_COLUMNS)
    fig_path = _figure(args.out_dir / f"{stem}.png", table, fitted)
    body = [*_body(table, fitted, args), f"Figure: {fig_path.name} (log-log). Run time {since(t0)['time_s']:.0f} s."]
    md = write_markdown(args.out_dir / f"{stem}.md", "How it grows: controller step, missions, first plan",
                        run_header(("numpy", "shapely", "daqp")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}, {runs_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
