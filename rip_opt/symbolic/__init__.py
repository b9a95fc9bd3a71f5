"""Symbolic layer: LTL parser, LTL → Büchi translation (LTL2BA pipeline), SymbolicController.

Stands alone (imports nothing else of rip_opt but :mod:`rip_opt.errors` and the stdlib-only
:mod:`rip_opt._lazy`).  See docs/concepts/symbolic-controller.md#symbolic-controller.
"""

from __future__ import annotations

from rip_opt._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "parse_ltl": "rip_opt.symbolic.parser",
    "tokenize": "rip_opt.symbolic.parser",
    "Formula": "rip_opt.symbolic.ast",
    "TrueConst": "rip_opt.symbolic.ast",
    "FalseConst": "rip_opt.symbolic.ast",
    "Atom": "rip_opt.symbolic.ast",
    "Not": "rip_opt.symbolic.ast",
    "And": "rip_opt.symbolic.ast",
    "Or": "rip_opt.symbolic.ast",
    "Implies": "rip_opt.symbolic.ast",
    "Iff": "rip_opt.symbolic.ast",
    "Next": "rip_opt.symbolic.ast",
    "Finally": "rip_opt.symbolic.ast",
    "Globally": "rip_opt.symbolic.ast",
    "Until": "rip_opt.symbolic.ast",
    "Release": "rip_opt.symbolic.ast",
    "to_nnf": "rip_opt.symbolic.ast",
    "atoms_of": "rip_opt.symbolic.ast",
    "Literal": "rip_opt.symbolic.guards",
    "Cube": "rip_opt.symbolic.guards",
    "Guard": "rip_opt.symbolic.guards",
    "translate": "rip_opt.symbolic.translation",
    "BuchiAutomaton": "rip_opt.symbolic.buchi",
    "SymbolicController": "rip_opt.symbolic.controller",
    "Action": "rip_opt.symbolic.actions",
    "Plan": "rip_opt.symbolic.actions",
    "WordStep": "rip_opt.symbolic.actions",
    "Admission": "rip_opt.symbolic.actions",
    "TeamController": "rip_opt.symbolic.team",
    "TeamAction": "rip_opt.symbolic.team",
    "parse_team_task": "rip_opt.symbolic.team",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
