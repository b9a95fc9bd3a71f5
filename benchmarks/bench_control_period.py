"""Compute per control period in big maps (issue 31): whole missions, and the parts — the diffeomorphism's
update when one more polygon is recognised, against a full rebuild, and the controller step with the map fixed.

Missions (``--missions K`` seeds per count, default 1): worlds of the same density with ``n`` polygons in
all (the wall included: a scenario holds at most 100 known and 100 unknown obstacles), half of them
known and half unknown familiar ones (recognised on the way, so the map grows while the robot drives); one
object at the world's goal (prior mean 0.25 m off), to be released in a 1 m square around the start.  Each
runs through :func:`rip_opt.run_mission` and reports the agent's compute per control period while the robot
moves (:class:`~rip_opt.sim.result.MissionResult` ``latency``: p50, p99, max, periods over ``dt / 2``),
its declared pauses (how many, how long, what for) and the real-time factor (simulated / wall time).

For each polygon count (default 10, 50, 100, 200) a seeded world at the same density
(:func:`~rip_opt.reactive.random_worlds.world_at_density`: 25 m² per polygon, a wall on the boundary,
two unknown convex obstacles) holds ``n + 1`` mapped polygons.  Each round picks the polygon that is
recognised last and times, on the same machine in the same run:

- ``full_unculled``: a full build with the collar conflicts cut by every piece (the loop as it was
  before the box culling; a few rounds only, it is slow);
- ``full``: a full build (``build_diffeomorphism``) of the ``n + 1`` polygons;
- ``incremental``: what the controller pays when the polygon is recognised — the cache's ``get`` with
  the map of the other ``n`` in it (key, then ``update_diffeomorphism``);
- ``step``: ``ReactiveController.step`` at random free poses with the map fixed (cached).

The incremental map is checked against the full one at random points (``max_abs_diff`` of ``h`` and
``Dh``).  Medians, p99 and max over rounds; the issue's targets are per-period compute max ≤ 25 ms
while moving with 100 polygons and p99 ≤ 5 ms, here for the map update plus a step.

    python benchmarks/bench_control_period.py [--quick] [--rounds N] [--poses N] [--seed S]
        [--polygons 10,50,100,200] [--unculled-rounds N] [--missions K] [--out-dir D]
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _density import mission_scenario, now, since, step_times
from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.agent import Agent, Command, Knowledge, Observation
from rip_opt.params.controller import DiffeoParams
from rip_opt.reactive import SensedWorld
from rip_opt.reactive import diffeomorphism as dm
from rip_opt.reactive.random_worlds import world_at_density
from rip_opt.sim.builtin_world import BuiltinWorld
from rip_opt.sim.loop import run_agent
from rip_opt.world.scenario import loads_scenario

TARGET_POLYGONS = 100
TARGET_MAX_S = 25e-3
TARGET_P99_S = 5e-3
METHODS = ("full_unculled", "full", "incremental", "step")
#: What a planning pause is for (the agent's declared pauses of planning work).
PLANNING_PAUSES = frozenset({"informative planning", "route around the obstacles", "footprint route", "release spot",
                             "put-aside spot", "grasp stance"})
CSV_COLUMNS = ["n_polygons", "method", "round", "time_s", "cpu_s", "world_seed", "max_abs_diff"]
MISSION_COLUMNS = ["n_polygons", "world_seed", "success", "status", "sim_time_s", "wall_time_s", "real_time_factor",
                   "periods", "period_p50_ms", "period_p99_ms", "period_max_ms", "over_budget", "cpu_p50_ms",
                   "cpu_p99_ms", "cpu_max_ms", "cpu_over_budget", "pauses", "pause_s", "pause_max_s", "pauses_by_kind",
                   "spread_updates", "lagging_periods"]


class _TimedAgent(Agent):
    """The agent, with the CPU time of this thread (``time.thread_time``) of every call that the agent counts
    as a control period (the call after a moving command that declared no pause) kept in ``cpu``: on a shared
    machine the wall clock also counts the time other processes held the core."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.cpu: list[float] = []
        self._last_moved = False

    def step(self, observation: Observation) -> Command | None:
        pauses = len(self.pauses)
        t0 = time.thread_time()
        command = super().step(observation)
        spent = time.thread_time() - t0
        if self._last_moved and len(self.pauses) == pauses:
            self.cpu.append(spent)
        self._last_moved = command is not None and command.moves
        return command


def run_missions(counts: Sequence[int], missions: int, seed: int) -> list[dict]:
    """One row per mission (module docstring)."""
    rows: list[dict] = []
    for n in counts:
        for k in range(missions):
            wseed = seed + n + 1000 * k
            world = world_at_density(wseed, max(n - 1, 1), n_convex=0)  # n with the wall
            scenario = loads_scenario(mission_scenario(world, f"density_{n}_{wseed}"))
            rng = np.random.default_rng(wseed)  # one stream for the agent and the world, as run_mission
            agent = _TimedAgent(Knowledge.from_scenario(scenario), rng=rng)
            result = run_agent(agent, BuiltinWorld(scenario), rng, scenario.name, wseed)
            lat = result.latency
            cpu = _stats(agent.cpu)
            budget = 0.5 * scenario.mission.dt
            kinds = Counter(w.split(" (")[0] for p in result.pauses for w in p.what.split("; "))
            rows.append({
                "n_polygons": n, "world_seed": wseed, "success": result.success, "status": result.status.value,
                "sim_time_s": result.sim_time, "wall_time_s": result.wall_time,
                "real_time_factor": result.sim_time / max(result.wall_time, 1e-9),
                "periods": lat.periods if lat else 0, "period_p50_ms": 1e3 * lat.p50 if lat else "",
                "period_p99_ms": 1e3 * lat.p99 if lat else "", "period_max_ms": 1e3 * lat.max if lat else "",
                "over_budget": lat.over_budget if lat else "", "cpu_p50_ms": 1e3 * cpu[0], "cpu_p99_ms": 1e3 * cpu[1],
                "cpu_max_ms": 1e3 * cpu[2], "cpu_over_budget": sum(1 for x in agent.cpu if x > budget),
                "pauses": len(result.pauses),
                "pause_s": sum(p.duration for p in result.pauses),
                "pause_max_s": max((p.duration for p in result.pauses), default=0.0),
                "pauses_by_kind": "; ".join(f"{w}: {c}" for w, c in kinds.most_common()),
                "spread_updates": agent.map_staging.spread_updates,
                "lagging_periods": agent.map_staging.lagging_periods})
    return rows


def _unculled(boxes: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.ones(len(boxes), dtype=bool)


def _max_diff(a: dm.Diffeomorphism, b: dm.Diffeomorphism, pts: np.ndarray) -> float:
    worst = 0.0
    for q in pts:
        ja, jb = a.evaluate(q), b.evaluate(q)
        worst = max(worst, float(np.abs(ja.h - jb.h).max()), float(np.abs(ja.jacobian - jb.jacobian).max()))
    return worst


def run(counts: Sequence[int], rounds: int, unculled_rounds: int, poses: int, seed: int) -> list[dict]:
    rows: list[dict] = []
    prm = DiffeoParams()
    for n in counts:
        wseed = seed + n
        world = world_at_density(wseed, n)
        mapped = list(world.familiar)
        ws, r = world.workspace, world.robot_radius
        rng = np.random.default_rng(wseed)
        size = float(ws.bounds[2])
        cache = dm.DiffeomorphismCache(capacity=1)  # holds the last map only: every get below updates it
        cache.get(ws, mapped, r, prm)
        picks = rng.permutation(len(mapped))[:rounds]
        for k, pick in enumerate(picks.tolist()):
            others = mapped[:pick] + mapped[pick + 1:]
            t0 = now()
            rebuilt = dm.build_diffeomorphism(ws, mapped, r, prm)
            rows.append({"n_polygons": n, "method": "full", "round": k, **since(t0),
                         "world_seed": wseed, "max_abs_diff": ""})
            cache.get(ws, others, r, prm)  # the map before the polygon is recognised (not timed)
            t0 = now()
            updated = cache.get(ws, mapped, r, prm)
            elapsed = since(t0)
            diff = _max_diff(rebuilt, updated, rng.uniform(0.0, size, (60, 2)))
            rows.append({"n_polygons": n, "method": "incremental", "round": k, **elapsed,
                         "world_seed": wseed, "max_abs_diff": diff})
        original = dm._overlapping
        dm._overlapping = _unculled
        try:
            for k in range(unculled_rounds):
                t0 = now()
                dm.build_diffeomorphism(ws, mapped, r, prm)
                rows.append({"n_polygons": n, "method": "full_unculled", "round": k, **since(t0),
                             "world_seed": wseed, "max_abs_diff": ""})
        finally:
            dm._overlapping = original
        sensed = SensedWorld(mapped_polygons=tuple(mapped), convex_obstacles=world.convex)
        for k, timed in enumerate(step_times(world, sensed, poses, rng)):
            rows.append({"n_polygons": n, "method": "step", "round": k, **timed, "world_seed": wseed,
                         "max_abs_diff": ""})
    return rows


def _stats(values: Sequence[float]) -> tuple[float, float, float]:
    a = np.asarray(values, dtype=float)
    if not len(a):
        return (float("nan"),) * 3
    return float(np.median(a)), float(np.percentile(a, 99)), float(a.max())


def _figure(path: Path, counts: Sequence[int], stats: dict, missions: Sequence[dict]) -> Path:
    fig, (ax, mx) = plt.subplots(1, 2, figsize=(12.0, 4.6))
    ns = sorted({int(r["n_polygons"]) for r in missions})
    for key, marker, label in (("p50", "o", "median"), ("p99", "s", "p99"), ("max", "^", "max")):
        if not ns:
            break
        wall = [max(float(r[f"period_{key}_ms"]) for r in missions if r["n_polygons"] == n) for n in ns]
        cpu = [max(float(r[f"cpu_{key}_ms"]) for r in missions if r["n_polygons"] == n) for n in ns]
        (line,) = mx.plot(ns, cpu, marker=marker, label=f"{label}, CPU time")
        mx.plot(ns, wall, marker=marker, linestyle=":", color=line.get_color(), label=f"{label}, wall clock")
    for axis in (ax, mx):
        axis.axhline(TARGET_MAX_S * 1e3, color="grey", linestyle="--", linewidth=0.8)
        axis.axhline(TARGET_P99_S * 1e3, color="grey", linestyle="-.", linewidth=0.8)
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel("polygons in the world")
    mx.set_ylabel("compute per control period while moving (ms)")
    mx.set_title("Missions: the agent's period (worst over seeds)")
    mx.legend(fontsize=7)
    labels = {"full_unculled": "full rebuild, unculled conflicts (before)", "full": "full rebuild",
              "incremental": "incremental update (cache)", "step": "controller step, map fixed"}
    for method, marker in zip(METHODS, "sox^", strict=True):
        ns = [n for n in counts if np.isfinite(stats[(n, method)][0])]
        if not ns:
            continue
        med = [stats[(n, method)][0] * 1e3 for n in ns]
        p99 = [stats[(n, method)][1] * 1e3 for n in ns]
        (line,) = ax.plot(ns, med, marker=marker, label=labels[method])
        ax.plot(ns, p99, linestyle=":", color=line.get_color())
    ax.axhline(TARGET_MAX_S * 1e3, color="grey", linestyle="--", linewidth=0.8)
    ax.axhline(TARGET_P99_S * 1e3, color="grey", linestyle="-.", linewidth=0.8)
    ax.text(counts[0], TARGET_MAX_S * 1e3 * 1.08, "25 ms (max target)", fontsize=7, color="grey")
    ax.text(counts[0], TARGET_P99_S * 1e3 * 1.08, "5 ms (p99 target)", fontsize=7, color="grey")
    ax.set_ylabel("time (ms); solid median, dotted p99")
    ax.set_title("Map update vs full rebuild, same density")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _mission_body(missions: Sequence[dict], per_count: int) -> list[str]:
    """The missions' paragraph, table and target lines (empty without missions)."""
    if not missions:
        return []
    table = []
    for n in sorted({int(r["n_polygons"]) for r in missions}):
        mine = [r for r in missions if r["n_polygons"] == n]
        kinds: Counter[str] = Counter()
        for r in mine:
            for part in filter(None, str(r["pauses_by_kind"]).split("; ")):
                what, count = part.rsplit(": ", 1)
                kinds[what] += int(count)
        table.append([n, f"{sum(bool(r['success']) for r in mine)}/{len(mine)}", sum(r["periods"] for r in mine),
                      float(np.median([r["period_p50_ms"] for r in mine])), max(r["period_p99_ms"] for r in mine),
                      max(r["period_max_ms"] for r in mine), sum(r["over_budget"] for r in mine),
                      float(np.median([r["cpu_p50_ms"] for r in mine])), max(r["cpu_p99_ms"] for r in mine),
                      max(r["cpu_max_ms"] for r in mine), sum(r["cpu_over_budget"] for r in mine),
                      sum(r["pauses"] for r in mine), sum(r["pause_s"] for r in mine),
                      max(r["pause_max_s"] for r in mine),
                      ", ".join(f"{w} {c}" for w, c in kinds.most_common()),
                      sum(int(r["spread_updates"]) for r in mine), sum(int(r["lagging_periods"]) for r in mine),
                      float(np.median([r["real_time_factor"] for r in mine]))])
    lines = [
        f"**Missions** ({per_count} seed(s) per count; same worlds, half the polygons known, half recognised on "
        "the way; grasp one object at the goal, release it at the start): the agent's compute per control "
        "period while the robot moves, wall clock (as `MissionResult.latency`) and this thread's CPU time (the "
        "wall clock also counts the time other processes held the core on a shared machine); the budget is "
        "dt/2 = 25 ms. Pauses: the declared ones (the robot stopped), by what they were for. Map work beyond "
        "the period's budget is spread over the next periods (the robot moving on a field whose map lags, "
        "the safety filter on every sensed polygon): how many such updates and periods. p99 and max are "
        "the worst over the seeds.",
        markdown_table(["polygons", "success", "periods", "wall p50 (ms)", "wall p99 (ms)", "wall max (ms)",
                        "wall > budget", "CPU p50 (ms)", "CPU p99 (ms)", "CPU max (ms)", "CPU > budget", "pauses",
                        "pause total (s)", "longest pause (s)", "pauses by kind", "spread map updates",
                        "periods on a lagging map", "real-time factor"], table),
    ]
    at = [row for row in table if row[0] == TARGET_POLYGONS]
    if at:
        row = at[0]
        cpu_max, wall_max, cpu_p99, wall_p99 = (float(row[k]) for k in (9, 5, 8, 4))
        cap, p99 = TARGET_MAX_S * 1e3, TARGET_P99_S * 1e3

        def verdict(value: float, bound: float) -> str:
            return "met" if value <= bound else "NOT met"

        lines.append(f"Targets at {TARGET_POLYGONS} polygons, moving: max ≤ {cap:.0f} ms — CPU {cpu_max:.2f} ms "
                     f"({verdict(cpu_max, cap)}), wall {wall_max:.2f} ms ({verdict(wall_max, cap)}); p99 ≤ {p99:.0f} "
                     f"ms — CPU {cpu_p99:.2f} ms ({verdict(cpu_p99, p99)}), wall {wall_p99:.2f} ms "
                     f"({verdict(wall_p99, p99)}).")
        other = [part for part in str(row[14]).split(", ") if part and part.rsplit(" ", 1)[0] not in PLANNING_PAUSES]
        lines.append(f"Pauses at {TARGET_POLYGONS} polygons only for planning (the informative planner, routes, "
                     f"release, put-aside and grasp spots): {'yes' if not other else 'no — also ' + ', '.join(other)}.")
    lines.append("**Parts** of a period, timed alone:")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 and 50 polygons, few rounds: seconds")
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--unculled-rounds", type=int, default=None)
    parser.add_argument("--poses", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--polygons", type=str, default=None)
    parser.add_argument("--missions", type=int, default=1, help="mission seeds per count (0: none)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    rounds = args.rounds if args.rounds is not None else (3 if args.quick else 30)
    unculled = args.unculled_rounds if args.unculled_rounds is not None else (1 if args.quick else 3)
    poses = args.poses if args.poses is not None else (20 if args.quick else 300)
    counts = [int(c) for c in (args.polygons or ("10,50" if args.quick else "10,50,100,200")).split(",")
              if c.strip()]
    if rounds < 1 or poses < 1 or unculled < 0 or args.missions < 0 or not counts or min(counts) < 1:
        parser.error("--rounds and --poses must be >= 1, --unculled-rounds and --missions >= 0, --polygons "
                     "positive integers")
    logging.disable(logging.WARNING)
    missions = run_missions(counts, args.missions, args.seed)
    rows = run(counts, rounds, unculled, poses, args.seed)
    stats = {(n, m): _stats([r["time_s"] for r in rows if r["n_polygons"] == n and r["method"] == m])
             for n in counts for m in METHODS}
    table = []
    for n in counts:
        inc, full, old, step = (stats[(n, m)] for m in ("incremental", "full", "full_unculled", "step"))
        diffs = [r["max_abs_diff"] for r in rows if r["n_polygons"] == n and r["method"] == "incremental"]
        pp, cpu = (_stats([a + b for a, b in zip(
            [r[col] for r in rows if r["n_polygons"] == n and r["method"] == "incremental"],
            [r[col] for r in rows if r["n_polygons"] == n and r["method"] == "step"], strict=False)])
            for col in ("time_s", "cpu_s"))
        table.append([n, old[0] * 1e3, full[0] * 1e3, inc[0] * 1e3, inc[1] * 1e3, inc[2] * 1e3,
                      old[0] / inc[0], full[0] / inc[0], step[0] * 1e3, step[1] * 1e3, step[2] * 1e3,
                      pp[1] * 1e3, pp[2] * 1e3, cpu[1] * 1e3, cpu[2] * 1e3, max(diffs)])
    stem = "control_period_quick" if args.quick else "control_period"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    mission_csv = write_csv(args.out_dir / f"{stem}_missions.csv", missions, MISSION_COLUMNS)
    fig_path = _figure(args.out_dir / f"{stem}.png", counts, stats, missions)
    body = [
        *_mission_body(missions, args.missions),
        f"Worlds at 25 m² per polygon (seed {args.seed} + n), {rounds} rounds per count (the polygon "
        f"recognised last drawn at random), {unculled} round(s) of the unculled build, {poses} controller "
        "steps at random free poses with the map fixed. Wall-clock times in ms; ratios of medians measured "
        "in this run. \"before\" = full rebuild with every collar cut by every piece (the conflict loop "
        "before the box culling, the rest of the build as now). \"update + step\" pairs each update "
        "with one step, the period in which a polygon is recognised; its CPU columns are this thread's CPU "
        "time. max abs diff = largest difference of h "
        "and Dh between the updated and the rebuilt map at 60 random points per round.",
        markdown_table(["polygons", "before (ms)", "full (ms)", "update median (ms)", "update p99 (ms)",
                        "update max (ms)", "before / update", "full / update", "step median (ms)",
                        "step p99 (ms)", "step max (ms)", "update + step p99 (ms)",
                        "update + step max (ms)", "update + step CPU p99 (ms)", "update + step CPU max (ms)",
                        "max abs diff"], table),
    ]
    if TARGET_POLYGONS in counts:
        row = table[counts.index(TARGET_POLYGONS)]
        ok_max = row[12] <= TARGET_MAX_S * 1e3
        ok_p99 = row[11] <= TARGET_P99_S * 1e3
        body.append(f"Targets at {TARGET_POLYGONS} polygons (the map update part of a period: update + "
                    f"step, wall clock): max ≤ {TARGET_MAX_S * 1e3:.0f} ms: {row[12]:.2f} ms "
                    f"({'met' if ok_max else 'NOT met'}); p99 ≤ {TARGET_P99_S * 1e3:.0f} ms: {row[11]:.2f} ms "
                    f"({'met' if ok_p99 else 'NOT met'}); CPU time max {row[14]:.2f} ms, p99 {row[13]:.2f} ms.")
    body.append(f"Figure: {fig_path.name} (log-log).")
    md = write_markdown(args.out_dir / f"{stem}.md", "Control period: missions, map update and step",
                        run_header(("numpy", "shapely", "daqp")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}, {mission_csv}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
