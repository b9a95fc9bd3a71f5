"""Compute per control period in big maps: the diffeomorphism's update when one more polygon is
recognised, against a full rebuild, and the controller step with the map fixed (issue 31).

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
        [--polygons 10,50,100,200] [--unculled-rounds N] [--out-dir D]
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import shapely
from shapely.geometry import Point

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.params.controller import DiffeoParams
from rip_opt.reactive import ReactiveController, SensedWorld
from rip_opt.reactive import diffeomorphism as dm
from rip_opt.reactive.random_worlds import RandomWorld, world_at_density

TARGET_POLYGONS = 100
TARGET_MAX_S = 25e-3
TARGET_P99_S = 5e-3
METHODS = ("full_unculled", "full", "incremental", "step")
CSV_COLUMNS = ["n_polygons", "method", "round", "time_s", "world_seed", "max_abs_diff"]


def _unculled(boxes: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.ones(len(boxes), dtype=bool)


def _max_diff(a: dm.Diffeomorphism, b: dm.Diffeomorphism, pts: np.ndarray) -> float:
    worst = 0.0
    for q in pts:
        ja, jb = a.evaluate(q), b.evaluate(q)
        worst = max(worst, float(np.abs(ja.h - jb.h).max()), float(np.abs(ja.jacobian - jb.jacobian).max()))
    return worst


def _free_poses(world: RandomWorld, body: float, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    blocked = shapely.unary_union(world.obstacles)
    size = float(world.workspace.bounds[2])
    out: list[np.ndarray] = []
    while len(out) < count:
        q = rng.uniform(body + 0.1, size - body - 0.1, 2)
        if blocked.distance(Point(q)) > body + 0.05:
            out.append(np.array([q[0], q[1], rng.uniform(-np.pi, np.pi)]))
    return out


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
            t0 = time.perf_counter()
            rebuilt = dm.build_diffeomorphism(ws, mapped, r, prm)
            rows.append({"n_polygons": n, "method": "full", "round": k, "time_s": time.perf_counter() - t0,
                         "world_seed": wseed, "max_abs_diff": ""})
            cache.get(ws, others, r, prm)  # the map before the polygon is recognised (not timed)
            t0 = time.perf_counter()
            updated = cache.get(ws, mapped, r, prm)
            elapsed = time.perf_counter() - t0
            diff = _max_diff(rebuilt, updated, rng.uniform(0.0, size, (60, 2)))
            rows.append({"n_polygons": n, "method": "incremental", "round": k, "time_s": elapsed,
                         "world_seed": wseed, "max_abs_diff": diff})
        original = dm._overlapping
        dm._overlapping = _unculled
        try:
            for k in range(unculled_rounds):
                t0 = time.perf_counter()
                dm.build_diffeomorphism(ws, mapped, r, prm)
                rows.append({"n_polygons": n, "method": "full_unculled", "round": k,
                             "time_s": time.perf_counter() - t0, "world_seed": wseed, "max_abs_diff": ""})
        finally:
            dm._overlapping = original
        controller = ReactiveController(ws, r, 0.5, 1.5, 3.0)
        sensed = SensedWorld(mapped_polygons=tuple(mapped), convex_obstacles=world.convex)
        body = r + controller.params.field_margin
        free = _free_poses(world, body, poses + 1, rng)
        controller.step(free[0], sensed, free[0][:2])  # builds the map once: the steps below reuse it
        for k, pose in enumerate(free[1:]):
            goal = pose[:2] + rng.uniform(-3.0, 3.0, 2)
            t0 = time.perf_counter()
            controller.step(pose, sensed, goal)
            rows.append({"n_polygons": n, "method": "step", "round": k, "time_s": time.perf_counter() - t0,
                         "world_seed": wseed, "max_abs_diff": ""})
    return rows


def _stats(values: Sequence[float]) -> tuple[float, float, float]:
    a = np.asarray(values, dtype=float)
    if not len(a):
        return (float("nan"),) * 3
    return float(np.median(a)), float(np.percentile(a, 99)), float(a.max())


def _figure(path: Path, counts: Sequence[int], stats: dict) -> Path:
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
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
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("sensed polygons")
    ax.set_ylabel("time (ms); solid median, dotted p99")
    ax.set_title("Map update vs full rebuild, same density")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="10 and 50 polygons, few rounds: seconds")
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--unculled-rounds", type=int, default=None)
    parser.add_argument("--poses", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--polygons", type=str, default=None)
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    rounds = args.rounds if args.rounds is not None else (3 if args.quick else 30)
    unculled = args.unculled_rounds if args.unculled_rounds is not None else (1 if args.quick else 3)
    poses = args.poses if args.poses is not None else (20 if args.quick else 300)
    counts = [int(c) for c in (args.polygons or ("10,50" if args.quick else "10,50,100,200")).split(",")
              if c.strip()]
    if rounds < 1 or poses < 1 or unculled < 0 or not counts or min(counts) < 1:
        parser.error("--rounds and --poses must be >= 1, --unculled-rounds >= 0, --polygons positive integers")
    logging.disable(logging.WARNING)
    rows = run(counts, rounds, unculled, poses, args.seed)
    stats = {(n, m): _stats([r["time_s"] for r in rows if r["n_polygons"] == n and r["method"] == m])
             for n in counts for m in METHODS}
    table = []
    for n in counts:
        inc, full, old, step = (stats[(n, m)] for m in ("incremental", "full", "full_unculled", "step"))
        diffs = [r["max_abs_diff"] for r in rows if r["n_polygons"] == n and r["method"] == "incremental"]
        per_period = [a + b for a, b in zip(
            [r["time_s"] for r in rows if r["n_polygons"] == n and r["method"] == "incremental"],
            [r["time_s"] for r in rows if r["n_polygons"] == n and r["method"] == "step"], strict=False)]
        pp = _stats(per_period)
        table.append([n, old[0] * 1e3, full[0] * 1e3, inc[0] * 1e3, inc[1] * 1e3, inc[2] * 1e3,
                      old[0] / inc[0], full[0] / inc[0], step[0] * 1e3, step[1] * 1e3, step[2] * 1e3,
                      pp[1] * 1e3, pp[2] * 1e3, max(diffs)])
    stem = "control_period_quick" if args.quick else "control_period"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    fig_path = _figure(args.out_dir / f"{stem}.png", counts, stats)
    body = [
        f"Worlds at 25 m² per polygon (seed {args.seed} + n), {rounds} rounds per count (the polygon "
        f"recognised last drawn at random), {unculled} round(s) of the unculled build, {poses} controller "
        "steps at random free poses with the map fixed. Wall-clock times in ms; ratios of medians measured "
        "in this run. \"before\" = full rebuild with every collar cut by every piece (the conflict loop "
        "before the box culling, the rest of the build as now). \"update + step\" pairs each update "
        "with one step, the period in which a polygon is recognised. max abs diff = largest difference of h "
        "and Dh between the updated and the rebuilt map at 60 random points per round.",
        markdown_table(["polygons", "before (ms)", "full (ms)", "update median (ms)", "update p99 (ms)",
                        "update max (ms)", "before / update", "full / update", "step median (ms)",
                        "step p99 (ms)", "step max (ms)", "update + step p99 (ms)",
                        "update + step max (ms)", "max abs diff"], table),
    ]
    if TARGET_POLYGONS in counts:
        row = table[counts.index(TARGET_POLYGONS)]
        ok_max = row[12] <= TARGET_MAX_S * 1e3
        ok_p99 = row[11] <= TARGET_P99_S * 1e3
        body.append(f"Targets at {TARGET_POLYGONS} polygons (the map update part of a period: update + "
                    f"step): max ≤ {TARGET_MAX_S * 1e3:.0f} ms: {row[12]:.2f} ms ({'met' if ok_max else 'NOT met'}); "
                    f"p99 ≤ {TARGET_P99_S * 1e3:.0f} ms: {row[11]:.2f} ms ({'met' if ok_p99 else 'NOT met'}).")
    body.append(f"Figure: {fig_path.name} (log-log).")
    md = write_markdown(args.out_dir / f"{stem}.md", "Control period: map update and step",
                        run_header(("numpy", "shapely", "daqp")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
