"""Real-time factor of whole missions (issue 30: ``rearrangement`` ≥ 100× real time, median of seeds 0–2).

Each round runs ``run_mission`` on the built-in scenario for every seed in a fresh interpreter and
records the simulated time, the wall time and the process CPU time of each mission.  The imports are done
before the clock starts: ``rip_opt.sim`` and the runner, and the two libraries a mission loads on first use
(networkx for the task's automaton, CasADi for the refinement: about 0.19 s and 0.12 s here, a tenth of a
rearrangement mission); ``--imports-in-clock`` leaves those two to the first mission, as a single
``rip-opt run`` pays them.  Per seed the report keeps the
fastest round (the one least disturbed by other load on the machine) and gives sim / wall and
sim / CPU; the headline is the median over the seeds.  ``--compare DIR`` runs another source tree (e.g.
a git worktree of an older commit, put first on ``PYTHONPATH``) in the same rounds, alternating which
goes first, and also checks that both give the same statuses and simulated times.

    python benchmarks/bench_mission_speed.py [--quick] [--scenario S] [--seeds N] [--rounds N] [--compare DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

TARGET_FACTOR = 100.0
CSV_COLUMNS = ["round", "source", "scenario", "seed", "status", "sim_s", "wall_s", "cpu_s"]
PROBE = """
import json, logging, sys, time
logging.disable(logging.WARNING)
from rip_opt.sim import run_mission
from rip_opt.sim.runner import MissionRunner  # imports before the clock
from rip_opt.world import load_scenario
if sys.argv[1] == "warm":  # the libraries a mission imports on first use, before the clock too
    import casadi, networkx
scenario = load_scenario(sys.argv[2])
for seed in map(int, sys.argv[3:]):
    wall, cpu = time.perf_counter(), time.process_time()
    result = run_mission(scenario, seed=seed)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(json.dumps({"seed": seed, "status": str(result.status), "sim_s": result.sim_time, "wall_s": wall,
                      "cpu_s": cpu}), flush=True)
"""


def _run(source: str | None, scenario: str, seeds: Sequence[int], warm: bool = True) -> list[dict]:
    env = dict(os.environ)
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join([source, *filter(None, [env.get("PYTHONPATH")])])
    out = subprocess.run([sys.executable, "-c", PROBE, "warm" if warm else "cold", scenario, *map(str, seeds)],
                         env=env, capture_output=True,
                         text=True, check=True, cwd=tempfile.gettempdir(), timeout=3600)
    return [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="one round of seed 0 of 'front'")
    parser.add_argument("--scenario", default=None, help="built-in scenario (default rearrangement)")
    parser.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (default 3)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (default 3)")
    parser.add_argument("--compare", default=None, help="another source tree timed in the same rounds")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    parser.add_argument("--imports-in-clock", action="store_true",
                        help="leave networkx's and CasADi's imports to the first mission (a single run's cost)")
    args = parser.parse_args(argv)
    scenario = args.scenario or ("front" if args.quick else "rearrangement")
    seeds = list(range(args.seeds or (1 if args.quick else 3)))
    rounds = args.rounds or (1 if args.quick else 3)
    if not seeds or rounds < 1:
        parser.error("--seeds and --rounds must be >= 1")
    sources: list[str | None] = [None]
    if args.compare:
        sources.append(str(Path(args.compare).resolve()))
    rows = []
    for k in range(rounds):
        for source in sources if k % 2 == 0 else sources[::-1]:
            for r in _run(source, scenario, seeds, warm=not args.imports_in_clock):
                rows.append({"round": k, "source": source or "sys.path", "scenario": scenario, **r})
    table, factors = [], {}
    for source in sources:
        name = source or "sys.path"
        best = {}
        for seed in seeds:
            sel = [r for r in rows if r["source"] == name and r["seed"] == seed]
            fastest = min(sel, key=lambda r: r["wall_s"])
            cpu = min(r["cpu_s"] for r in sel)
            best[seed] = (fastest["sim_s"] / fastest["wall_s"], fastest["sim_s"] / cpu)
            table.append([name, seed, fastest["status"], fastest["sim_s"], fastest["wall_s"], cpu,
                          best[seed][0], best[seed][1]])
        factors[name] = (statistics.median(b[0] for b in best.values()), statistics.median(b[1] for b in best.values()))
    body = [
        f"Scenario `{scenario}`, seeds {seeds}, {rounds} round(s); per seed the fastest round. "
        "Factor = simulated time / wall time (or / process CPU time). "
        + ("networkx and CasADi imported by the first mission (in the clock)." if args.imports_in_clock
           else "Every import before the clock (networkx and CasADi too)."),
        markdown_table(["source", "seed", "status", "sim (s)", "wall (s)", "cpu (s)", "× wall", "× cpu"], table),
    ]
    for name, (wall, cpu) in factors.items():
        line = f"`{name}`: median {wall:.1f}× real time on wall clock, {cpu:.1f}× on CPU time"
        if scenario == "rearrangement" and len(seeds) >= 3:  # the target is set on this case
            line += f" (target ≥ {TARGET_FACTOR:.0f}× on wall clock: {'met' if wall >= TARGET_FACTOR else 'NOT met'})"
        body.append(line + ".")
    if len(sources) == 2:
        a, b = "sys.path", str(sources[1])
        same = ({(r["seed"], r["status"], r["sim_s"]) for r in rows if r["source"] == a}
                == {(r["seed"], r["status"], r["sim_s"]) for r in rows if r["source"] == b})
        ratio_wall = factors[a][0] / factors[b][0]
        ratio_cpu = factors[a][1] / factors[b][1]
        body.append(f"Against `{b}` in the same rounds: {ratio_wall:.2f}× on wall clock, {ratio_cpu:.2f}× on CPU "
                    f"time; statuses and simulated times {'the same' if same else 'DIFFERENT'}.")
    stem = "mission_speed_quick" if args.quick else "mission_speed"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    md = write_markdown(args.out_dir / f"{stem}.md", "Mission real-time factor",
                        run_header(("numpy", "shapely", "daqp")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
