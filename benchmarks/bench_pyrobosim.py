"""pyrobosim's packaged worlds: cross-room tasks × worlds × seeds → success rate, wall time, collisions.

Each task is a mission on a world that ships with pyrobosim (``pyrobosim/data/*.yaml``), loaded by
:func:`rip_opt.world.pyrobosim_world.load_pyrobosim_world` with its seed, and run by
:func:`rip_opt.sim.run_mission` with the same seed.  A success is counted only when the executed word
is accepted by the task's independent semantics (:func:`rip_opt.sim.audit.task_accepts`) and the
clearance recomputed from the trace is non-negative; ``collisions`` counts runs that ended in a
collision (the goal is 0).  The tasks cover single moves between rooms, two-object tasks, ``G !grasp``
and until orderings, written in pyrobosim's vocabulary (locations, rooms, categories) where it says so.

    python benchmarks/bench_pyrobosim.py [--quick] [--seeds N] [--worlds A,B] [--out-dir D]

Needs the ``pyrobosim`` extra.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

#: (world, task): thirteen cross-room tasks over the four packaged worlds.
TASKS: tuple[tuple[str, str], ...] = (
    ("test_world", "F(grasp(apple0) & F release(apple0, table0))"),
    ("test_world", "F(grasp(water0) & F release(water0, my_desk))"),
    ("test_world", "G !grasp(gala) & F(grasp(banana0) & F release(banana0, counter0))"),
    ("test_world", "(!grasp(water1) U release(soda, counter0)) & F(grasp(water1) & F release(water1, table0))"),
    ("test_world_multirobot", "F(grasp(soda) & F release(soda, my_desk))"),
    ("test_world_multirobot",
     "F(grasp(banana1) & F release(banana1, table0)) & F(grasp(apple0) & F release(apple0, counter0))"),
    ("test_world_multirobot", "G !grasp(water1) & F(grasp(apple0) & F release(apple0, table0))"),
    ("pddlstream_simple_world", "F(grasp(apple1) & F release(apple1, desk0))"),
    ("pddlstream_simple_world",
     "F(grasp(water1) & F release(water1, counter0)) & F(grasp(banana1) & F release(banana1, table0))"),
    ("pddlstream_simple_world",
     "(!grasp(apple2) U release(apple0, table0)) & F(grasp(apple2) & F release(apple2, counter0))"),
    ("roscon_2024_workshop_world", "F(grasp(waste0) & F release(waste0, dumpster))"),
    ("roscon_2024_workshop_world",
     "F(grasp(bread0) & F release(bread0, table)) & F(grasp(soda0) & F release(soda0, desk))"),
    ("roscon_2024_workshop_world", "G !grasp(waste1) & F(grasp(snacks0) & F release(snacks0, charger))"),
)
#: The tasks of ``--quick``: one per world.
QUICK = (0, 6, 8, 10)

CSV_COLUMNS = ["world", "task", "seed", "status", "accepted", "collision", "trace_clearance", "load_s",
               "wall_s", "sim_time_s", "reason"]


def data_folder() -> Path:
    import pyrobosim

    return Path(os.path.dirname(pyrobosim.__file__)) / "data"


def run_case(world: str, task: str, seed: int) -> dict:
    """One mission: load ``world`` with ``seed`` and ``task``, run it with ``seed``, audit the result."""
    from rip_opt.errors import RipOptError
    from rip_opt.sim import run_mission
    from rip_opt.sim.audit import task_accepts, trace_clearance
    from rip_opt.world.pyrobosim_world import PyrobosimOptions, load_pyrobosim_world

    row: dict = {"world": world, "task": task, "seed": seed}
    t0 = time.perf_counter()
    try:
        scenario = load_pyrobosim_world(data_folder() / f"{world}.yaml", PyrobosimOptions(task=task, seed=seed))
    except RipOptError as exc:
        row.update(status="load_error", accepted=False, collision=False, trace_clearance="",
                   load_s=time.perf_counter() - t0, wall_s=time.perf_counter() - t0, sim_time_s="",
                   reason=" ".join(str(exc).split())[:300])
        return row
    row["load_s"] = time.perf_counter() - t0
    result = run_mission(scenario, seed=seed)
    accepted = bool(result.success and task_accepts(result.task, result.letters))
    clearance = trace_clearance(scenario, result)
    row.update(status=result.status.value, accepted=accepted and clearance >= 0.0,
               collision=result.collision is not None, trace_clearance=clearance,
               wall_s=time.perf_counter() - t0, sim_time_s=result.sim_time,
               reason="" if result.success else " ".join(result.reason.split())[:300])
    return row


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one task per world, one seed")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per task (default 2, 1 with --quick)")
    parser.add_argument("--worlds", type=str, default=None,
                        help="comma-separated world names to keep (default: every packaged world)")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    seeds = args.seeds or (1 if args.quick else 2)
    if seeds < 1:
        parser.error("--seeds must be at least 1")
    logging.disable(logging.WARNING)
    cases = [TASKS[k] for k in QUICK] if args.quick else list(TASKS)
    if args.worlds is not None:
        keep = [w.strip() for w in args.worlds.split(",") if w.strip()]
        unknown = sorted(set(keep) - {w for w, _ in TASKS})
        if unknown or not keep:
            parser.error(f"--worlds: unknown world(s) {', '.join(unknown) or '(none given)'}; the packaged worlds are "
                         f"{', '.join(dict.fromkeys(w for w, _ in TASKS))}")
        cases = [(w, t) for w, t in cases if w in keep]
    rows = []
    for world, task in cases:
        for seed in range(seeds):
            rows.append(run_case(world, task, seed))
            r = rows[-1]
            sys.stderr.write(f"{world} seed {seed}: {r['status']} ({r['wall_s']:.1f} s) {task}\n")
    worlds = list(dict.fromkeys(w for w, _ in cases))
    table = []
    for label in [*worlds, "all"]:
        sel = [r for r in rows if label == "all" or r["world"] == label]
        ok = sum(bool(r["accepted"]) for r in sel)
        table.append([label, f"{ok}/{len(sel)}", sum(bool(r["collision"]) for r in sel),
                      float(np.median([r["wall_s"] for r in sel])), float(np.sum([r["wall_s"] for r in sel]))])
    stem = "pyrobosim_quick" if args.quick else "pyrobosim"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    body = [
        f"{len(cases)} task(s) × {seeds} seed(s) on pyrobosim's packaged worlds; a success is an accepted word "
        "(independent semantics) with non-negative trace clearance:",
        markdown_table(["world", "successes", "collisions", "median wall time (s)", "total wall time (s)"], table),
        "Runs:",
        markdown_table(["world", "seed", "status", "wall time (s)", "task", "reason"],
                       [[r["world"], r["seed"], r["status"], r["wall_s"], f"`{r['task']}`", r["reason"][:120]]
                        for r in rows]),
    ]
    md = write_markdown(args.out_dir / f"{stem}.md", "pyrobosim worlds", run_header(("numpy", "shapely", "pyrobosim")),
                        body)
    sys.stdout.write(f"wrote {csv_path} and {md}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
