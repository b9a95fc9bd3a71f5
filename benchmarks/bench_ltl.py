"""Benchmark of the LTL → Büchi translation (and the symbolic controller's first plan).

Families: sequencing-n ``F(a1 & F(a2 & … F an))`` (n = 2..6), coverage-n ``F a1 & … & F an``,
recurrence-n ``GF a1 & … & GF an``, pick-and-place-k ``∧_i F(grasp(mi) & F release(mi, li))``
(k = 1..4, action atoms, also planned by SymbolicController) and sequenced patrolling
``GF(a & F(b & F c))``.  For each instance: median translation time over repeats, Büchi states and
edges, the ltl2ba 1.3 state count where DESIGN §4 lists one and our/ltl2ba ratio, and the time
ratio to the previous instance of the family (all measured in the same run).
Targets: pick-and-place-3 in ≤ 0.2 s with ≤ 40 states (ltl2ba), pick-and-place-4 in ≤ 2 s.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import markdown_table, run_header, write_csv, write_markdown

from rip_opt.symbolic import SymbolicController, translate

LTL2BA_STATES = {
    "sequencing-2": 3,
    "sequencing-3": 4,
    "recurrence-2": 3,
    "coverage-3": 8,
    "pick-and-place-2": 12,
    "pick-and-place-3": 40,
    "pick-and-place-4": 132,
    "patrolling-3": 9,
}
TARGET_SECONDS = {"pick-and-place-3": 0.2, "pick-and-place-4": 2.0}


def sequencing(n: int) -> str:
    text = f"a{n}"
    for i in range(n - 1, 0, -1):
        text = f"a{i} & F({text})"
    return f"F({text})"


def coverage(n: int) -> str:
    return " & ".join(f"F a{i}" for i in range(1, n + 1))


def recurrence(n: int) -> str:
    return " & ".join(f"GF a{i}" for i in range(1, n + 1))


def pick_and_place(k: int) -> str:
    return " & ".join(f"F(grasp(m{i}) & F release(m{i}, l{i}))" for i in range(1, k + 1))


def instances(quick: bool) -> list[tuple[str, str, int, str]]:
    """(family, name, size, formula) of every benchmark instance."""
    top = 4 if quick else 6
    out = []
    out += [("sequencing", f"sequencing-{n}", n, sequencing(n)) for n in range(2, top + 1)]
    out += [("coverage", f"coverage-{n}", n, coverage(n)) for n in range(2, top)]
    out += [("recurrence", f"recurrence-{n}", n, recurrence(n)) for n in range(2, top)]
    out += [("pick-and-place", f"pick-and-place-{k}", k, pick_and_place(k)) for k in range(1, 5)]
    out += [("patrolling", "patrolling-3", 3, "GF(a & F(b & F c))")]
    return out


def median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(statistics.median(times))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer sizes and repeats (seconds)")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (default 3 quick, 9 full)")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "results"))
    args = parser.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 9)
    rows = []
    previous: dict[str, float] = {}
    for family, name, size, formula in instances(args.quick):
        automaton = translate(formula)
        seconds = median_seconds(lambda f=formula: translate(f), repeats)
        reference = LTL2BA_STATES.get(name)
        target = TARGET_SECONDS.get(name)
        row = {
            "family": family,
            "instance": name,
            "size": size,
            "method": "translate",
            "median_s": seconds,
            "states": automaton.n_states,
            "edges": automaton.n_edges,
            "ltl2ba_states": reference if reference is not None else "",
            "states_ratio_vs_ltl2ba": automaton.n_states / reference if reference else "",
            "time_ratio_vs_previous": seconds / previous[family] if family in previous else "",
            "target_s": target if target is not None else "",
            "status": "ok"
            if (reference is None or automaton.n_states <= reference) and (target is None or seconds <= target)
            else "missed target",
        }
        previous[family] = seconds
        rows.append(row)
        if family == "pick-and-place":
            objects = [f"m{i}" for i in range(1, size + 1)]
            regions = [f"l{i}" for i in range(1, size + 1)]
            plan_seconds = median_seconds(
                lambda f=formula, o=objects, r=regions: SymbolicController(f, o, r), repeats
            )
            controller = SymbolicController(formula, objects, regions)
            rows.append({
                **row,
                "method": "controller_first_plan",
                "median_s": plan_seconds,
                "time_ratio_vs_previous": plan_seconds / seconds,
                "target_s": "",
                "status": f"plan of {len(controller.plan().prefix)} actions",
            })
    out = Path(args.out)
    columns = list(rows[0].keys())
    write_csv(out / "bench_ltl.csv", rows, columns)
    table = markdown_table(
        ["instance", "method", "median [s]", "states", "edges", "ltl2ba", "states/ltl2ba", "time ratio", "target [s]",
         "status"],
        [[r["instance"], r["method"], r["median_s"], r["states"], r["edges"], r["ltl2ba_states"],
          r["states_ratio_vs_ltl2ba"], r["time_ratio_vs_previous"], r["target_s"], r["status"]] for r in rows],
    )
    note = (
        "time ratio: translate rows = time / previous instance of the family; controller rows = "
        "controller construction (translation + product + first plan) / translation time."
    )
    write_markdown(
        out / "bench_ltl.md",
        "LTL → Büchi translation",
        {**run_header(("networkx",)), "mode": "quick" if args.quick else "full", "repeats": str(repeats)},
        [table, note],
    )
    for row in rows:
        sys.stdout.write(
            f"{row['instance']:18s} {row['method']:22s} {row['median_s']:9.4f} s  states={row['states']:4d} "
            f"edges={row['edges']:5d}  {row['status']}\n"
        )
    return 0 if all(r["status"] != "missed target" for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
