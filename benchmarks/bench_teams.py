"""Teams (issue 27): random team missions for soundness, and the warehouse's makespan with 1, 2 and 3 robots.

Random missions (:func:`rip_opt.sweep.random_teams.random_team_scenario`: a room, 2–3 objects, 2–3 robots, a
random team task with plain and robot-qualified atoms): success rate; false successes (a success whose team
word the independent lasso semantics of ``tests/symbolic/test_symbolic_oracle.py`` rejects, or whose trace,
recomputed with shapely, has a negative clearance between two robots, a robot and an object, or a robot or
carried object and the world; must be 0); collisions (must be 0); deadlocks (typed ``deadlock`` ends; target 0).

Makespan: ``warehouse_team`` with ``team_size`` 1, 2 and 3 on the same seeds; the simulated time of the
team's mission, and the ratios 2/1 and 3/1 (targets ≤ 0.6 and ≤ 0.45).

    python benchmarks/bench_teams.py [--quick] [--missions N] [--first K] [--seeds N] [--world W] [--jobs N]
                                       [--out-dir D]

``--quick``: 4 random missions and one warehouse seed.  Full: 200 random missions and 3 warehouse seeds.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from shapely.geometry import Point

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "symbolic"))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.sim import run_mission
from rip_opt.sim.result import MissionResult, MissionStatus
from rip_opt.sweep.random_teams import random_team_scenario
from rip_opt.symbolic.team import parse_team_task
from rip_opt.world import Scenario

CSV_COLUMNS = ["kind", "seed", "robots", "task", "status", "success", "collision", "false_success", "deadlock",
               "min_clearance", "sim_s", "wall_s"]


def recomputed_clearance(scenario: Scenario, result: MissionResult) -> float:
    """The smallest clearance of the run recomputed with shapely from every robot's samples (module docstring)."""
    obstacles = [o.geometry for o in scenario.all_obstacles]
    outline = scenario.workspace.boundary_geometry
    radii = {o.name: o.radius for o in scenario.objects}
    worst = np.inf
    tracks = []
    for member, robot in zip(result.members, scenario.team, strict=True):
        trace = member.trace
        r = robot.spec.radius
        for pose, held, objects in zip(trace.poses, trace.holding, trace.object_positions, strict=True):
            disk = Point(pose[0], pose[1])
            worst = min(worst, outline.exterior.distance(disk) - r if outline.contains(disk) else -r,
                        *(g.distance(disk) - r for g in obstacles))
            for j, name in enumerate(trace.object_names):
                if j != held:
                    worst = min(worst, disk.distance(Point(*objects[j])) - r - radii[name])
            if held >= 0:
                carried = Point(*objects[held])
                rho = radii[trace.object_names[held]]
                worst = min(worst, outline.exterior.distance(carried) - rho, *(g.distance(carried) - rho
                                                                             for g in obstacles))
        tracks.append((trace.times, trace.poses[:, :2], r))
    for i, (ti, pi, ri) in enumerate(tracks):
        for tj, pj, rj in tracks[i + 1:]:
            if len(ti) and len(tj):
                rows = np.clip(np.searchsorted(tj, ti, side="right") - 1, 0, len(tj) - 1)
                worst = min(worst, *(Point(*a).distance(Point(*b)) - ri - rj
                                     for a, b in zip(pi, pj[rows], strict=True)))
    return float(worst)


def one_random(seed: int, world: str = "sim") -> dict:
    from test_symbolic_oracle import holds  # type: ignore[import-not-found]  # tests/symbolic, on the path

    scenario = random_team_scenario(seed)
    wall = time.perf_counter()
    result = run_mission(scenario, seed=seed, world=world)
    wall = time.perf_counter() - wall
    clearance = recomputed_clearance(scenario, result) if result.members else float("nan")
    false = False
    if result.success:
        formula = parse_team_task(scenario.task, [m.name for m in scenario.team])
        false = not holds(formula, [w.letter for w in result.word], [frozenset()]) or not clearance > 0
    return {"kind": "random", "seed": seed, "robots": len(scenario.team), "task": scenario.task,
            "status": str(result.status), "success": result.success,
            "collision": result.collision is not None or clearance < -1e-9, "false_success": false,
            "deadlock": result.status is MissionStatus.DEADLOCK, "min_clearance": clearance,
            "sim_s": result.sim_time, "wall_s": wall}


def one_warehouse(seed: int, size: int) -> dict:
    wall = time.perf_counter()
    result = run_mission("warehouse_team", seed=seed, team_size=size)
    wall = time.perf_counter() - wall
    return {"kind": "warehouse_team", "seed": seed, "robots": size, "task": "", "status": str(result.status),
            "success": result.success, "collision": result.collision is not None, "false_success": False,
            "deadlock": result.status is MissionStatus.DEADLOCK, "min_clearance": result.min_clearance_overall,
            "sim_s": result.sim_time, "wall_s": wall}


def run(missions: int, seeds: int, jobs: int = 1, first: int = 0, world: str = "sim") -> list[dict]:
    from joblib import Parallel, delayed

    calls = [delayed(one_random)(2700 + k, world) for k in range(first, first + missions)]
    calls += [delayed(one_warehouse)(s, n) for s in range(seeds) for n in (1, 2, 3)]
    return list(Parallel(n_jobs=jobs)(calls))


def summary(rows: list[dict]) -> list[str]:
    body = []
    rand = [r for r in rows if r["kind"] == "random"]
    table = []
    for n in (2, 3):
        sel = [r for r in rand if r["robots"] == n]
        if sel:
            table.append([n, len(sel), sum(r["success"] for r in sel) / len(sel), sum(r["false_success"] for r in sel),
                          sum(r["collision"] for r in sel), sum(r["deadlock"] for r in sel),
                          statistics.median(r["wall_s"] for r in sel)])
    body.append(markdown_table(["robots", "missions", "success rate", "false successes", "collisions",
                                "deadlocks", "median wall s"], table))
    ends: dict[str, int] = {}
    for r in rand:
        ends[r["status"]] = ends.get(r["status"], 0) + 1
    body.append("Random missions by end: " + ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) + ".")
    ware = [r for r in rows if r["kind"] == "warehouse_team"]
    by_seed: dict[int, dict[int, dict]] = {}
    for r in ware:
        by_seed.setdefault(r["seed"], {})[r["robots"]] = r
    wtable = []
    ratios: dict[int, list[float]] = {2: [], 3: []}
    for seed, runs in sorted(by_seed.items()):
        one = runs.get(1)
        line = [seed, *(f"{runs[n]['sim_s']:.1f} ({runs[n]['status']})" if n in runs else "-" for n in (1, 2, 3))]
        for n in (2, 3):
            if one and one["success"] and n in runs and runs[n]["success"]:
                ratios[n].append(runs[n]["sim_s"] / one["sim_s"])
        wtable.append(line)
    if wtable:
        body.append(markdown_table(["seed", "1 robot: s", "2 robots: s", "3 robots: s"], wtable))
        for n, target in ((2, 0.6), (3, 0.45)):
            if ratios[n]:
                mean = statistics.mean(ratios[n])
                body.append(f"Makespan {n} robots / 1 robot: mean {mean:.3f} over {len(ratios[n])} seed(s) "
                            f"(target ≤ {target}: {'met' if mean <= target else 'NOT met'}).")
    bad = sum(r["collision"] or r["false_success"] for r in rows)
    body.append(f"Targets: 0 collisions and 0 false successes: {'met' if bad == 0 else 'NOT met'}; deadlocks: "
                f"{sum(r['deadlock'] for r in rows)}.")
    return body


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="4 random missions, one warehouse seed")
    parser.add_argument("--missions", type=int, default=None, help="random missions (default 200)")
    parser.add_argument("--seeds", type=int, default=None, help="warehouse_team seeds (default 3)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--first", type=int, default=0, help="index of the first random mission (default 0)")
    parser.add_argument("--world", choices=("sim", "irsim"), default="sim",
                        help="the world of the random missions (default sim; the warehouse runs in sim)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    missions = args.missions if args.missions is not None else (4 if args.quick else 200)
    seeds = args.seeds if args.seeds is not None else (1 if args.quick else 3)
    if missions < 0 or seeds < 0 or missions + seeds == 0:
        parser.error("--missions and --seeds must be >= 0, not both 0")
    rows = run(missions, seeds, max(1, args.jobs), max(0, args.first), args.world)
    stem = "teams_quick" if args.quick else "teams"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    md = write_markdown(args.out_dir / f"{stem}.md", "Teams: soundness and makespan",
                        run_header(("numpy", "shapely")), summary(rows))
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0 if not any(r["collision"] or r["false_success"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
