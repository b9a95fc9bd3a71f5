"""Failures on feasible tasks (issue 25): the soundness study's trial on the hard families only.

Each trial is :func:`rip_opt.sweep.studies.soundness.soundness_trial` on a world of
:mod:`rip_opt.sweep.hard_worlds` (feasible by construction: a movable object in the only doorway or
corridor, a region barely larger than the object, a robot near the plausibility limits, a movable object in
the door that only the range scan finds).  Reported: missions, successes, false successes (success with a
word the independent lasso semantics reject or a negative clearance; target 0) and failures on feasible
tasks (target 0), each classified by its typed cause.

    python benchmarks/bench_hard_families.py [--quick] [--seeds N] [--first-seed S] [--jobs N] [--out F.csv]

Full: 40 seeds × 5 families = 200 missions; ``--quick``: one seed per family.  The CSV is resumable: rows
already in ``--out`` are not run again.
"""

from __future__ import annotations

import argparse
import csv
import logging
import sys
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from rip_opt.sweep.hard_worlds import HARD_FAMILIES

RESULTS_DIR = Path(__file__).resolve().parent / "results"
FIELDS = ("family", "seed", "success", "false_success", "failed_feasible", "failure_cause", "mission_status",
          "fix_actions", "trace_clearance", "mission_s", "reason")


def _trial(job: tuple[str, int]) -> dict[str, object]:
    from rip_opt.sweep.studies.soundness import soundness_trial

    family, seed = job
    measured = soundness_trial({"family": family}, seed)
    row: dict[str, object] = {"family": family, "seed": seed, **measured.values, **measured.timings}
    return {key: row.get(key, "") for key in FIELDS}


def _done(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def report(rows: Sequence[dict[str, str]]) -> str:
    """A markdown table per family and the failures by cause."""
    lines = ["| family | missions | successes | false successes | failures on feasible tasks |",
             "|---|---|---|---|---|"]
    for family in HARD_FAMILIES:
        mine = [r for r in rows if r["family"] == family]
        lines.append(f"| {family} | {len(mine)} | {sum(r['success'] == 'True' for r in mine)} | "
                     f"{sum(r['false_success'] == 'True' for r in mine)} | "
                     f"{sum(r['failed_feasible'] == 'True' for r in mine)} |")
    lines.append(f"| all | {len(rows)} | {sum(r['success'] == 'True' for r in rows)} | "
                 f"{sum(r['false_success'] == 'True' for r in rows)} | "
                 f"{sum(r['failed_feasible'] == 'True' for r in rows)} |")
    causes = Counter((r["family"], r["failure_cause"]) for r in rows if r["failed_feasible"] == "True")
    if causes:
        lines += ["", "| family | cause of failure | missions | example (seed: reason) |", "|---|---|---|---|"]
        for (family, cause), count in sorted(causes.items()):
            example = next(r for r in rows if r["family"] == family and r["failure_cause"] == cause
                           and r["failed_feasible"] == "True")
            reason = example["reason"]
            reason = reason[reason.find("(failed: ") + 9:] if "(failed: " in reason else reason  # the cause's part
            lines.append(f"| {family} | {cause} | {count} | {example['seed']}: {reason[:200]} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="one seed per family")
    parser.add_argument("--seeds", type=int, default=None, help="seeds per family (default 40, quick 1)")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--out", type=Path, default=None, help="CSV file (default benchmarks/results/…)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    seeds = args.seeds if args.seeds is not None else (1 if args.quick else 40)
    out = args.out or RESULTS_DIR / f"hard_families{'_quick' if args.quick else ''}.csv"
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = _done(out)
    done = {(r["family"], int(r["seed"])) for r in rows}
    jobs = [(f, s) for s in range(args.first_seed, args.first_seed + seeds) for f in HARD_FAMILIES
            if (f, s) not in done]
    new_file = not out.exists()
    with out.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=FIELDS)
        if new_file:
            writer.writeheader()
        with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            for row in pool.map(_trial, jobs):
                writer.writerow(row)
                handle.flush()
                rows.append({k: str(v) for k, v in row.items()})
    text = report([r for r in rows if args.first_seed <= int(r["seed"]) < args.first_seed + seeds])
    out.with_suffix(".md").write_text(text, encoding="utf-8")
    sys.stdout.write(text)
    bad = sum(r["false_success"] == "True" for r in rows)
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
