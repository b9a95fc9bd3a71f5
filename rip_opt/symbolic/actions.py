"""The symbolic controller's vocabulary: actions, plans, the steps of the executed word and failures.

An :class:`Action` is one manipulation predicate (``grasp(o)`` or ``release(o, r)``); its letter is
the single-atom set the task's automaton reads.  A :class:`Plan` is a prefix of actions followed by
a cycle (empty when the robot may idle).  A :class:`WordStep` is any executed letter, the empty one
included (a put-down outside every region).  Both product engines (:mod:`rip_opt.symbolic.explicit`,
:mod:`rip_opt.symbolic.lazy`) and the controller speak these types.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from typing import Any, Literal

logger = logging.getLogger(__name__)

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_GRASP = re.compile(r"^grasp\(([A-Za-z_][A-Za-z0-9_]*)\)$")
_RELEASE = re.compile(r"^release\(([A-Za-z_][A-Za-z0-9_]*), ([A-Za-z_][A-Za-z0-9_]*)\)$")

Node = tuple[Any, str | None]
"""A product state: (automaton state, held object or None); the state is an int (explicit) or a
tuple of configurations (lazy)."""


@dataclass(frozen=True, order=True)
class Action:
    """A manipulation action: ``grasp(obj)`` or ``release(obj, region)``.

    Parameters
    ----------
    kind : {"grasp", "release"}
        Which action.
    obj : str
        The object's name.
    region : str, optional
        The target region's name (``release`` only).
    """

    kind: Literal["grasp", "release"]
    obj: str
    region: str | None = None

    @property
    def atom(self) -> str:
        """The atom string of the action (``grasp(m1)``, ``release(m1, l1)``)."""
        return f"grasp({self.obj})" if self.kind == "grasp" else f"release({self.obj}, {self.region})"

    @property
    def letter(self) -> frozenset[str]:
        """The single-action letter ``{atom}``."""
        return frozenset({self.atom})

    @staticmethod
    def from_atom(atom: str) -> Action | None:
        """The action of an atom string, or None when the atom is not an action."""
        match = _GRASP.match(atom)
        if match:
            return Action("grasp", match.group(1))
        match = _RELEASE.match(atom)
        if match:
            return Action("release", match.group(1), match.group(2))
        return None

    def __str__(self) -> str:
        return self.atom


@dataclass(frozen=True)
class Plan:
    """Actions still to do: ``prefix`` once, then ``cycle`` forever (empty cycle = idle forever)."""

    prefix: tuple[Action, ...]
    cycle: tuple[Action, ...]

    @property
    def idles(self) -> bool:
        """Whether the plan ends by idling (no action needed after the prefix)."""
        return not self.cycle


@dataclass(frozen=True)
class WordStep:
    """One executed step as a letter of the task's word, and what the gripper holds after it.

    ``letter`` is the set of atoms true at the step: ``{grasp(o)}`` for a grasp,
    ``{release(o, r)}`` for a put-down inside region ``r``, ``frozenset()`` (the empty letter ``∅``)
    for a put-down outside every region.  ``holding_after`` is the gripper's content after the step.
    """

    letter: frozenset[str]
    holding_after: str | None

    @staticmethod
    def of(action: Action) -> WordStep:
        """The step of a manipulation action (a grasp holds the object, a release empties the gripper)."""
        return WordStep(action.letter, action.obj if action.kind == "grasp" else None)


@dataclass(frozen=True)
class Admission:
    """Whether some steps keep the task satisfiable; ``reason`` names the constraint when not ``ok``."""

    ok: bool
    reason: str = ""


@dataclass(frozen=True)
class Failure:
    """An action that failed, the automaton states it was tried from, and what the gripper held."""

    action: Action
    states: frozenset[int]
    holding: str | None

    def describe(self) -> str:
        held = "nothing" if self.holding is None else self.holding
        states = ", ".join(str(s) for s in sorted(self.states))
        return f"{self.action} failed at automaton state(s) {{{states}}} holding {held}"


def _gripper_step(holding: str | None, action: Action) -> tuple[bool, str | None]:
    """(allowed, held afterwards) for ``action`` when the gripper holds ``holding``."""
    if action.kind == "grasp":
        return holding is None, action.obj
    return holding == action.obj, None
