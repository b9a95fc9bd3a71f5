"""``rip-opt ltl FORMULA``: translate an LTL formula, print its Büchi automaton and, for a task, the plan.

A formula whose atoms are all action predicates (``grasp(o)``, ``release(o, r)``) and that has no
``X`` is a task: the command also prints the planned action sequence (prefix, then the cycle, or
"idle" when nothing has to be repeated).  Objects and regions default to those the formula names;
``--objects`` / ``--regions`` give the full scenario lists.  An atom written like an action whose
names are not identifiers ``[A-Za-z_][A-Za-z0-9_]*`` (e.g. ``grasp(é)``) is bad input (exit code 2):
the message says to rename it.
"""

from __future__ import annotations

import argparse
import re
import sys
from typing import Any

from rip_opt.commands import EXIT_FAILED
from rip_opt.output_paths import check_file, write_text


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "ltl", help="translate an LTL formula to a Büchi automaton (and plan it if it is a task)"
    )
    parser.add_argument("formula", help='LTL formula, e.g. "F(grasp(m1) & F release(m1, l1))"')
    parser.add_argument("--dot", metavar="FILE", default=None, help="write the automaton as Graphviz text")
    parser.add_argument("--objects", default=None, help="comma-separated object names (default: from formula)")
    parser.add_argument("--regions", default=None, help="comma-separated region names (default: from formula)")
    parser.set_defaults(func=run)


_ACTION_SHAPE = re.compile(r"^(grasp|release)\(.*\)$")
"""An atom written like an action, whatever its arguments (an action only when they are identifiers)."""


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [name.strip() for name in text.split(",") if name.strip()]


def run(args: argparse.Namespace) -> int:
    from rip_opt.errors import TaskError, TaskInfeasible
    from rip_opt.symbolic import SymbolicController, parse_ltl, translate
    from rip_opt.symbolic.ast import atoms_of, uses_next
    from rip_opt.symbolic.controller import Action

    if args.dot:
        check_file(args.dot, what="--dot file")
    formula = parse_ltl(args.formula)
    automaton = translate(formula)
    out = sys.stdout
    out.write(f"formula: {formula}\n")
    out.write(
        f"Büchi automaton: {automaton.n_states} states, {automaton.n_edges} edges, "
        f"initial {automaton.initial}, accepting {sorted(automaton.accepting)}\n"
    )
    for source, target in sorted(automaton.graph.edges):
        out.write(f"  {source} -> {target}: {automaton.graph.edges[source, target]['guard']}\n")
    if args.dot:
        write_text(args.dot, automaton.to_dot(), "--dot file")
        out.write(f"wrote {args.dot}\n")
    atoms = sorted(atoms_of(formula))
    misnamed = [atom for atom in atoms if _ACTION_SHAPE.match(atom) and Action.from_atom(atom) is None]
    if misnamed:
        raise TaskError(f"not a task: the object and region names in {misnamed[0]} must be identifiers "
                        "[A-Za-z_][A-Za-z0-9_]* (ASCII letters, digits and _, not starting with a digit); "
                        "rename them")
    actions = [Action.from_atom(atom) for atom in atoms]
    if uses_next(formula) or not actions or any(a is None for a in actions):
        out.write("not a task (needs action atoms only and no X): no plan\n")
        return 0
    objects = _names(args.objects) or sorted({a.obj for a in actions if a is not None})
    regions = _names(args.regions) or sorted({a.region for a in actions if a is not None and a.region})
    if not regions:
        regions = ["here"] if args.regions is None else regions
    try:
        controller = SymbolicController(args.formula, objects, regions)
    except TaskInfeasible as exc:
        out.write(f"task infeasible: {exc}\n")
        return EXIT_FAILED
    except TaskError as exc:
        raise TaskError(f"not an admissible task: {exc}") from exc
    plan = controller.plan()
    out.write(f"objects: {', '.join(objects)}; regions: {', '.join(regions)}\n")
    if controller.pruned_edges:
        out.write(f"pruned {len(controller.pruned_edges)} edge(s) that need several actions at once\n")
    out.write("plan prefix: " + (", ".join(str(a) for a in plan.prefix) or "(none)") + "\n")
    out.write("plan cycle:  " + (", ".join(str(a) for a in plan.cycle) if plan.cycle else "idle") + "\n")
    return 0
