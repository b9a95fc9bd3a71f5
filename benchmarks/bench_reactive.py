"""Time per control step of the reactive controller (field + CBF-QP filter) against the number of
mapped polygons.

For each polygon count (default 1, 5, 10, 20) a seeded random world is built (star-shaped polygons
in a square workspace scaled so they fit, plus two unknown convex obstacles), the diffeomorphism is
built once (timed separately: it is cached between steps), and the full ``ReactiveController.step``
is timed at random free poses, with the field and the filter parts reported apart.  Target: median
full step ≤ 0.4 ms with 10 polygons.

    python benchmarks/bench_reactive.py [--quick] [--poses N] [--seed S] [--polygons 1,5,10,20] [--out-dir D]
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Point

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.params.controller import ControllerParams
from rip_opt.reactive import ReactiveController, SensedWorld
from rip_opt.reactive.random_worlds import random_world

TARGET_S = 0.4e-3
TARGET_POLYGONS = 10
CSV_COLUMNS = ["n_polygons", "pose", "world_seed", "build_s", "step_s", "field_s", "filter_s",
               "filter_status", "filter_active"]


def run(counts: Sequence[int], poses: int, seed: int) -> list[dict]:
    rows = []
    for n in counts:
        size = max(10.0, 4.0 * np.sqrt(n + 2))
        world = random_world(seed + n, size=size, n_polygons=n, n_convex=2, wall_probability=0.0,
                             max_tries=20000)
        ctl = ReactiveController(world.workspace, world.robot_radius, 0.5, 1.5, 3.0, ControllerParams())
        sensed = SensedWorld(mapped_polygons=world.familiar, convex_obstacles=world.convex)
        t0 = time.perf_counter()
        ctl.diffeomorphism(sensed, world.robot_radius + ctl.params.field_margin)
        build = time.perf_counter() - t0
        rng = np.random.default_rng(seed)
        blocked = shapely.unary_union(world.obstacles).buffer(world.robot_radius + 0.05)
        k = 0
        while k < poses:
            q = rng.uniform(0.5, size - 0.5, 2)
            if blocked.contains(Point(q)):
                continue
            pose = np.array([*q, rng.uniform(-np.pi, np.pi)])
            ctl.step(pose, sensed, world.goal)  # warm (first call per pose may touch caches)
            t = time.perf_counter()
            step = ctl.step(pose, sensed, world.goal)
            total = time.perf_counter() - t
            rows.append({"n_polygons": n, "pose": k, "world_seed": seed + n, "build_s": build,
                         "step_s": total, "field_s": step.field_time, "filter_s": step.filter_time,
                         "filter_status": step.filter_status, "filter_active": step.filter_active})
            k += 1
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="few poses, finishes in seconds")
    parser.add_argument("--poses", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--polygons", type=str, default="1,5,10,20")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    poses = args.poses or (30 if args.quick else 400)
    counts = [int(c) for c in args.polygons.split(",") if c.strip()]
    if poses < 1 or not counts or min(counts) < 0:
        parser.error("--poses must be >= 1 and --polygons non-negative integers")
    logging.disable(logging.WARNING)
    rows = run(counts, poses, args.seed)
    table = []
    med = {}
    for n in counts:
        sel = [r for r in rows if r["n_polygons"] == n]
        med[n] = float(np.median([r["step_s"] for r in sel]))
        table.append([n, len(sel), sel[0]["build_s"] * 1e3, med[n] * 1e3,
                      float(np.median([r["field_s"] for r in sel])) * 1e3,
                      float(np.median([r["filter_s"] for r in sel])) * 1e3,
                      float(np.percentile([r["step_s"] for r in sel], 90)) * 1e3, med[n] / med[counts[0]]])
    stem = "reactive_quick" if args.quick else "reactive"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    body = [
        f"{poses} random free poses per polygon count, seed {args.seed}; default ControllerParams "
        "(CBF-QP through the DAQP fast path). Times are wall-clock per call; the diffeomorphism "
        "build is done once per map and cached. Ratio = median step / median step with "
        f"{counts[0]} polygon(s), same run.",
        markdown_table(["polygons", "poses", "build (ms)", "step median (ms)", "field median (ms)",
                        "filter median (ms)", "step p90 (ms)", "ratio"], table),
    ]
    if TARGET_POLYGONS in med:
        verdict = "met" if med[TARGET_POLYGONS] <= TARGET_S else "NOT met"
        body.append(f"Target: full step ≤ {TARGET_S * 1e3:.1f} ms median with {TARGET_POLYGONS} polygons: "
                    f"{med[TARGET_POLYGONS] * 1e3:.3f} ms ({verdict}).")
    md = write_markdown(args.out_dir / f"{stem}.md", "Reactive controller step time",
                        run_header(("numpy", "scipy", "shapely", "daqp", "clarabel")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
