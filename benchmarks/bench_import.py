"""Import time of ``rip_opt.sim`` against ``import cvxpy`` (issue 13: target ≤ 0.3× in the same run).

Every measurement is a fresh interpreter that times one ``import`` statement with ``time.perf_counter``
around it (the interpreter's own start-up is left out); the statements run in alternating order, one
round holding each statement once, and the report gives medians over the rounds and the median of the
per-round ratios.  Statements: ``import rip_opt.sim`` (the target), ``import cvxpy`` (the yardstick),
``import numpy`` (the floor every statement pays) and ``import rip_opt.sim.runner`` (what the first
mission loads on top).  ``--compare DIR`` adds ``import rip_opt.sim`` from another source tree (e.g. a
git worktree of an older commit, put first on ``PYTHONPATH``) to the same rounds.

Bytecode: ``--bytecode env`` runs with the environment as it is (with ``PYTHONDONTWRITEBYTECODE=1``
every import of rip_opt compiles its sources, while installed packages such as cvxpy ship compiled
files); ``--bytecode cached`` gives all statements one warmed ``PYTHONPYCACHEPREFIX`` so both sides
read compiled files, as a normal install does after the first run; ``both`` (default) reports each.

    python benchmarks/bench_import.py [--quick] [--rounds N] [--bytecode env|cached|both] [--compare DIR] [--out-dir D]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _report import RESULTS_DIR, markdown_table, run_header, write_csv, write_markdown

TARGET_RATIO = 0.3
CSV_COLUMNS = ["bytecode", "round", "statement", "source", "import_s"]
PROBE = "import time\nt = time.perf_counter()\nimport {module}\nprint(time.perf_counter() - t)\n"


def _environment(bytecode: str, prefix: Path, source: str | None) -> dict[str, str]:
    env = dict(os.environ)
    if bytecode == "cached":
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(prefix)
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join([source, *filter(None, [env.get("PYTHONPATH")])])
    return env


def _time_import(module: str, env: Mapping[str, str]) -> float:
    """Seconds of ``import module`` in a fresh interpreter (start-up excluded); raises if it fails."""
    out = subprocess.run([sys.executable, "-c", PROBE.format(module=module)], env=dict(env), cwd=tempfile.gettempdir(),
                         capture_output=True, text=True, check=True, timeout=300)
    return float(out.stdout.strip().splitlines()[-1])


def run(rounds: int, modes: Sequence[str], compare: str | None) -> list[dict]:
    """Rows of ``CSV_COLUMNS``: every statement once per round, the order rotating between rounds."""
    statements: list[tuple[str, str | None]] = [("rip_opt.sim", None), ("cvxpy", None), ("numpy", None),
                                                ("rip_opt.sim.runner", None)]
    if compare is not None:
        statements.append(("rip_opt.sim", compare))
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_import_pycache_") as tmp:
        prefix = Path(tmp)
        for mode in modes:
            if mode == "cached":  # compile once into the prefix for every source tree
                for module, source in statements:
                    _time_import(module, _environment(mode, prefix, source))
            for k in range(rounds):
                shift = k % len(statements)
                for module, source in statements[shift:] + statements[:shift]:
                    seconds = _time_import(module, _environment(mode, prefix, source))
                    rows.append({"bytecode": mode, "round": k, "statement": f"import {module}",
                                 "source": source or "sys.path", "import_s": seconds})
    return rows


def _summary(rows: Sequence[Mapping], mode: str, compare: str | None) -> tuple[list[list], float, float | None]:
    sel = [r for r in rows if r["bytecode"] == mode]
    keys = sorted({(r["statement"], r["source"]) for r in sel})
    by_round: dict[tuple[str, str], dict[int, float]] = {key: {} for key in keys}
    for r in sel:
        by_round[(r["statement"], r["source"])][int(r["round"])] = float(r["import_s"])
    cvx = by_round[("import cvxpy", "sys.path")]
    table = []
    ratios: dict[tuple[str, str], float] = {}
    for key in keys:
        times = by_round[key]
        ratio = statistics.median(times[k] / cvx[k] for k in times)
        ratios[key] = ratio
        table.append([key[0], key[1], len(times), statistics.median(times.values()) * 1e3,
                      min(times.values()) * 1e3, ratio])
    old = ratios.get(("import rip_opt.sim", compare)) if compare is not None else None
    return table, ratios[("import rip_opt.sim", "sys.path")], old


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="3 rounds, the environment's bytecode setting only")
    parser.add_argument("--rounds", type=int, default=None, help="rounds of alternating fresh imports (default 7)")
    parser.add_argument("--bytecode", choices=("env", "cached", "both"), default=None)
    parser.add_argument("--compare", type=str, default=None,
                        help="another source tree whose rip_opt.sim is timed in the same rounds")
    parser.add_argument("--out-dir", type=Path, default=RESULTS_DIR)
    args = parser.parse_args(argv)
    rounds = args.rounds or (3 if args.quick else 7)
    if rounds < 1:
        parser.error("--rounds must be >= 1")
    bytecode = args.bytecode or ("env" if args.quick else "both")
    modes = ("env", "cached") if bytecode == "both" else (bytecode,)
    compare = str(Path(args.compare).resolve()) if args.compare else None
    rows = run(rounds, modes, compare)
    body = [
        f"{rounds} rounds per bytecode mode; each round times every statement once in a fresh interpreter, "
        "in an order that rotates between rounds. Ratio = median over rounds of (time / `import cvxpy` "
        "in the same round). `PYTHONDONTWRITEBYTECODE` in this run: "
        f"{os.environ.get('PYTHONDONTWRITEBYTECODE', 'unset')!r}.",
    ]
    verdicts = []
    for mode in modes:
        table, ratio, old = _summary(rows, mode, compare)
        body.append(f"Bytecode `{mode}`:")
        body.append(markdown_table(["statement", "source", "rounds", "median (ms)", "min (ms)", "ratio to cvxpy"],
                                   table))
        verdict = "met" if ratio <= TARGET_RATIO else "NOT met"
        verdicts.append(verdict)
        line = f"Target `import rip_opt.sim` ≤ {TARGET_RATIO}× `import cvxpy` ({mode}): {ratio:.3f} ({verdict})"
        if old is not None:
            line += f"; the compared tree: {old:.3f}"
        body.append(line + ".")
    stem = "import_quick" if args.quick else "import"
    csv_path = write_csv(args.out_dir / f"{stem}.csv", rows, CSV_COLUMNS)
    md = write_markdown(args.out_dir / f"{stem}.md", "Import time of rip_opt.sim against cvxpy",
                        run_header(("numpy", "shapely", "cvxpy", "daqp")), body)
    sys.stdout.write(md.read_text(encoding="utf-8") + f"\nCSV: {csv_path}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
