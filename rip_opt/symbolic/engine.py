"""The interface both product engines offer the symbolic controller.

:class:`~rip_opt.symbolic.explicit.ExplicitProduct` builds the whole automaton and product up front;
:class:`~rip_opt.symbolic.lazy.LazyEngine` builds them as its searches reach them.  The controller
holds one of them as a :class:`ProductEngine` and never asks which.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

from rip_opt.symbolic.actions import Action, Node

PlanFound = tuple[list[tuple[Node, Action]], int, Node]
"""A plan from a search: its (node, action) steps, its cost ``|prefix| + |cycle|`` and the node it
ends in (the start of the cycle, or an idle-accepting node)."""


class ProductEngine(Protocol):
    """What the controller needs from a product of the task automaton with the gripper.

    ``initial`` is the set of initial automaton states, ``pruned_edges`` the automaton edges no
    single-action letter satisfies (explicit engine; empty for the lazy one).  The engine reads the
    controller's ``banned`` set of ``(state, held, action)`` triples; :meth:`refresh` is called after
    it changed.
    """

    initial: frozenset[Any]
    pruned_edges: list[tuple[int, int]]

    def refresh(self) -> None:
        """Recompute whatever depends on the banned actions."""

    def plan(self, starts: list[Node], aim: Any = None) -> PlanFound | None:
        """The best plan from any of ``starts`` (through automaton state ``aim`` first, if given)."""

    def post(self, states: frozenset[Any], letter: frozenset[str]) -> frozenset[Any]:
        """The automaton states reached from ``states`` by reading ``letter``."""

    def viable(self, states: frozenset[Any], holding: str | None) -> bool:
        """Whether some plan is left from ``states`` with the gripper holding ``holding``."""

    def accepts(self, prefix: Sequence[frozenset[str]], cycle: Sequence[frozenset[str]]) -> bool:
        """Whether the automaton accepts ``prefix · cycle^ω``."""

    def why_unsatisfiable(self) -> str:
        """Why no plan exists (appended to the controller's message)."""
