"""The action log of a mission: one slot per action, in the order the actions *started*.

A slot is reserved when an action starts (so a Fix step that runs inside a release gets the index after
it) and filled when it ends; the trace points at the innermost running action.  The log also collects
the planner calls and replanning events, so an action's record lists those made while it ran, and the
executed word: one letter per finished step that changed the world (:class:`WordLetter`).
"""

from __future__ import annotations

from rip_opt.agent.outcome import FailureKind, Outcome
from rip_opt.agent.records import ActionKind, ActionRecord, PlanRecord, ReplanEvent, WordLetter


class ActionLog:
    """Slots, planner calls, replanning events and the executed word of one run."""

    def __init__(self) -> None:
        self._slots: list[ActionRecord | None] = []
        self.plans: list[PlanRecord] = []
        self.replans: list[ReplanEvent] = []
        self.word: list[WordLetter] = []
        self.causes: list[FailureKind] = []
        self.current = -1
        self.last_index = -1

    def begin(self) -> int:
        """Reserve the slot of an action that starts now; the trace points at it while it runs."""
        index = len(self._slots)
        self._slots.append(None)
        self.current = index
        return index

    def end(self, index: int, record: ActionRecord) -> None:
        """Fill the slot of a finished action; the trace goes back to the action that contains it."""
        self._slots[index] = record
        self.last_index = index
        enclosing = [k for k, a in enumerate(self._slots) if a is None]
        self.current = enclosing[-1] if enclosing else -1

    def mark(self) -> tuple[int, int]:
        """Where the planner-call and replanning lists stand now (for :meth:`grasp_record`)."""
        return len(self.plans), len(self.replans)

    def grasp_record(self, index: int, atom: str, obj: str, start_time: float, end_time: float,
                     outcome: Outcome, mark: tuple[int, int], fix: bool) -> ActionRecord:
        """The record of a grasp: its planner calls and replans since ``mark`` and its grasp statistics."""
        return ActionRecord(index, atom, ActionKind.GRASP, obj, None, start_time, end_time, outcome.ok,
                            outcome.reason, fix=fix, replans=tuple(self.replans[mark[1]:]),
                            plans=tuple(self.plans[mark[0]:]), det_at_grasp=outcome.det_at_grasp,
                            estimate_at_grasp=outcome.estimate_at_grasp)

    def letter(self, time: float, letter: frozenset[str], index: int, fix: bool) -> None:
        """Append a letter of the executed word."""
        self.word.append(WordLetter(float(time), frozenset(letter), index, fix))

    def failed(self, outcome: Outcome) -> None:
        """Remember the cause of a failed action (for the result)."""
        if outcome.cause is not None:
            self.causes.append(outcome.cause)

    def records(self) -> tuple[ActionRecord, ...]:
        return tuple(a for a in self._slots if a is not None)
