"""The same seeded missions in the built-in world and in IR-SIM (issue 24): does the autonomy hold where it does
not own the truth?

Each mission is a random soundness mission (:func:`rip_opt.sweep.random_tasks.soundness_mission`: a random
variant of a scenario family with a random task) run once with ``world="sim"`` and once with
``world="irsim"``, same seed.  Per world: success rate, collisions (IR-SIM's flags or the world's exact
clearance; must be 0), false successes (a success whose word the independent LTL semantics rejects or whose
trace, recomputed with shapely, collides; must be 0), and wall time per simulated second; between the worlds,
on the missions both finished successfully: the median ratio IR-SIM / built-in of path length and of mission
time, and how many missions ended differently.

    python benchmarks/bench_worlds.py [--quick] [--missions N] [--jobs N] [--out-dir D]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

from rip_opt.sim import run_mission
from rip_opt.sim.audit import is_false_success, trace_clearance
from rip_opt.sweep.random_tasks import SOUNDNESS_FAMILIES, soundness_mission

CSV_COLUMNS = ["mission", "family", "seed", "template", "world", "status", "success", "collision",
               "false_success", "min_clearance", "path_m", "sim_s", "wall_s"]


def one(k: int) -> list[dict]:
    """Mission ``k`` in both worlds (its two rows)."""
    family = SOUNDNESS_FAMILIES[k % len(SOUNDNESS_FAMILIES)]
    seed = 1000 + k
    mission = soundness_mission(family, seed)
    rows = []
    for world in ("sim", "irsim"):
        wall = time.perf_counter()
        result = run_mission(mission.scenario, seed=seed, world=world)
        wall = time.perf_counter() - wall
        clearance = trace_clearance(mission.scenario, result)
        rows.append({"mission": k, "family": family, "seed": seed, "template": mission.template, "world": world,
                     "status": str(result.status), "success": result.success,
                     "collision": result.collision is not None or clearance < -1e-9,
                     "false_success": is_false_success(mission.scenario, result), "min_clearance": clearance,
                     "path_m": result.path_length, "sim_s": result.sim_time, "wall_s": wall})
    return rows


def run(missions: int, jobs: int = 1) -> list[dict]:
    """Every mission in both worlds, on ``jobs`` processes (wall times are then per process)."""
    from joblib import Parallel, delayed

    done = Parallel(n_jobs=jobs)(delayed(one)(k) for k in range(missions))
    return [row for rows in done for row in rows]


def summary(rows: list[dict]) -> list[str]:
    body = []
    table = []
    for world in ("sim", "irsim"):
        sel = [r for r in rows if r["world"] == world]
        sim = sum(r["sim_s"] for r in sel)
        table.append([world, len(sel), sum(r["success"] for r in sel) / max(len(sel), 1),
                      sum(r["collision"] for r in sel), sum(r["false_success"] for r in sel),
                      sum(r["wall_s"] for r in sel) / max(sim, 1e-9)])
    body.append(markdown_table(["world", "missions", "success rate", "collisions", "false successes",
                                "wall s per simulated s"], table))
    pairs: dict[int, dict[str, dict]] = {}
    for r in rows:
        pairs.setdefault(r["mission"], {})[r["world"]] = r
    both = [p for p in pairs.values() if p["sim"]["success"] and p["irsim"]["success"]]
    differ = [p for p in pairs.values() if p["sim"]["status"] != p["irsim"]["status"]]
    if both:
        path = statistics.median(p["irsim"]["path_m"] / max(p["sim"]["path_m"], 1e-9) for p in both)
        times = statistics.median(p["irsim"]["sim_s"] / max(p["sim"]["sim_s"], 1e-9) for p in both)
        body.append(f"On the {len(both)} missions both worlds finished successfully: median IR-SIM / built-in "
                    f"path length {path:.3f}, mission time {times:.3f}.")
    body.append(f"Missions that ended differently in the two worlds: {len(differ)} of {len(pairs)}"
                + (": " + ", ".join(f"{p['sim']['family']}/{p['sim']['seed']} ({p['sim']['status']} vs "
                                     f"{p['irsim']['status']})" for p in differ) if differ else "") + ".")
    bad = sum(r["collision"] or r["false_success"] for r in rows)
    body.append(f"Targets: 0 collisions and 0 false successes in both worlds: {'met' if bad == 0 else 'NOT met'}.")
    return body


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="two missions")
    parser.add_argument("--missions", type=int, default=None, help="missions (default 100)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    missions = args.missions or (2 if args.quick else 100)
    if missions < 1:
        parser.error("--missions must be >= 1")
    rows = run(missions, max(1, args.jobs))
    stem = "worlds_quick" if args.quick else "worlds"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    md = write_markdown(args.out_dir / f"{stem}.md", "The same missions in the built-in world and in IR-SIM",
                        run_header(("numpy", "shapely", "ir-sim")), summary(rows))
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0 if not any(r["collision"] or r["false_success"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
