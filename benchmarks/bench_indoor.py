"""Indoor worlds: the informative planner's first plan across 1, 2 and 3 rooms, and the indoor mission.

Part 1: :func:`rip_opt.world.indoor.door_world` with ``rooms`` = 1, 2, 3 (doors of ``--door`` m, the
object in the last room), the planner asked from the start pose with ``stop_at_first`` (the first
informative node ends the search) and no escalation, once with the straight-line biased input
(``goal_field = False``, the paper's f_U) and once guided by the grid geodesic distance
(``goal_field = True``); iterations, time and status per seed.  Part 2: wall and simulated time of
``run_mission("indoor_flat")`` per seed, with its status.

    python benchmarks/bench_indoor.py [--quick] [--seeds N] [--door W] [--out-dir D]
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.belief import Belief, Camera
from rip_opt.informative import InformativeTreePlanner
from rip_opt.sim import run_mission
from rip_opt.world import load_scenario
from rip_opt.world.indoor import door_world

CSV_COLUMNS = ["part", "rooms", "method", "seed", "status", "iterations", "time_s", "sim_time_s"]
MAX_ITERATIONS = 32_000


def first_plans(rooms: Sequence[int], seeds: int, door: float) -> list[dict]:
    rows = []
    for k in rooms:
        scenario = door_world(door, rooms=k)
        for method, field in (("straight", False), ("geodesic", True)):
            params = {"goal_field": field, "stop_at_first": True, "escalation_rounds": 0,
                      "max_iterations": MAX_ITERATIONS}
            planner_params = type(scenario.planner)(**{**scenario.planner.__dict__, **params})
            planner = InformativeTreePlanner(
                scenario.workspace, Camera.for_robot(scenario.robot), planner_params,
                robot_radius=scenario.robot.radius + scenario.controller.field_margin,
                object_radii={o.name: o.radius for o in scenario.objects})
            for seed in range(seeds):
                belief = Belief.from_objects(scenario.objects)
                t0 = time.perf_counter()
                plan = planner.plan(scenario.robot.start_pose, belief, 0, seed=seed)
                rows.append({"part": "first_plan", "rooms": k, "method": method, "seed": seed,
                             "status": str(getattr(plan.status, "value", plan.status)),
                             "iterations": plan.iterations, "time_s": time.perf_counter() - t0,
                             "sim_time_s": ""})
    return rows


def missions(seeds: int) -> list[dict]:
    rows = []
    scenario = load_scenario("indoor_flat")
    for seed in range(seeds):
        t0 = time.perf_counter()
        result = run_mission(scenario, seed=seed)
        rows.append({"part": "mission", "rooms": 3, "method": "indoor_flat", "seed": seed,
                     "status": result.status.value, "iterations": "", "time_s": time.perf_counter() - t0,
                     "sim_time_s": result.sim_time})
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one seed each, finishes in about a minute")
    parser.add_argument("--seeds", type=int, default=None)
    parser.add_argument("--door", type=float, default=1.0)
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    seeds = args.seeds or (1 if args.quick else 3)
    if seeds < 1:
        parser.error("--seeds must be at least 1")
    logging.disable(logging.WARNING)
    rows = first_plans((1, 2, 3), seeds, args.door) + missions(seeds)
    table = []
    for k in (1, 2, 3):
        cells: list[object] = [k]
        for method in ("straight", "geodesic"):
            sel = [r for r in rows if r["part"] == "first_plan" and r["rooms"] == k and r["method"] == method]
            ok = [r for r in sel if r["status"] == "success"]
            cells += [f"{len(ok)}/{len(sel)}", float(np.median([r["iterations"] for r in sel])),
                      float(np.median([r["time_s"] for r in sel]))]
        straight = [r["iterations"] for r in rows if r["part"] == "first_plan" and r["rooms"] == k
                    and r["method"] == "straight"]
        geodesic = [r["iterations"] for r in rows if r["part"] == "first_plan" and r["rooms"] == k
                    and r["method"] == "geodesic"]
        cells.append(float(np.median(straight)) / max(1.0, float(np.median(geodesic))))
        table.append(cells)
    mission_rows = [r for r in rows if r["part"] == "mission"]
    stem = "indoor_quick" if args.quick else "indoor"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    body = [
        f"First informative plan in `door_world(door={args.door:g}, rooms=k)` (stop at the first informative "
        f"node, at most {MAX_ITERATIONS:,} iterations, no escalation), medians over {seeds} seed(s):",
        markdown_table(["rooms", "straight ok", "straight iterations", "straight time (s)", "geodesic ok",
                        "geodesic iterations", "geodesic time (s)", "iterations straight / geodesic"], table),
        "Mission `indoor_flat`:",
        markdown_table(["seed", "status", "wall time (s)", "simulated time (s)"],
                       [[r["seed"], r["status"], r["time_s"], r["sim_time_s"]] for r in mission_rows]),
        f"Median mission wall time: {float(np.median([r['time_s'] for r in mission_rows])):.2f} s.",
    ]
    md = write_markdown(args.out_dir / f"{stem}.md", "Indoor worlds", run_header(("numpy", "scipy", "shapely")),
                        body)
    sys.stdout.write(f"wrote {csv_path} and {md}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
