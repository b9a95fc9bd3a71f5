"""Exception types of rip_opt.

Every error the library raises on bad input or an impossible request is one of these, with a
message that says what to change.  They all derive from :class:`RipOptError` (so do the formulations'
:class:`~rip_opt.formulations.cbf_qp.CbfQpError` and :class:`~rip_opt.formulations.info_refine.InfoRefineError`);
the ones about bad values also derive from :class:`ValueError` so generic callers can catch them the
usual way.  A solver that fails does not raise: it returns a result with a failure status (a tree
plan kept, a braking command) that says why.  The
command line exits with code 2 for those (bad input) and 1 for the others (a task that cannot be done,
a planner or solver that failed).
"""

from __future__ import annotations

# The root lives in rip_opt.formulations (which may import nothing of rip_opt) so that the
# formulations' errors derive from it too; this module is where callers import it from.
from rip_opt.formulations.errors import RipOptError

__all__ = [
    "AutomatonTooLarge",
    "BeliefError",
    "GeometryError",
    "LTLSyntaxError",
    "OutputError",
    "ParameterError",
    "PlanningError",
    "RipOptError",
    "ScenarioError",
    "TaskError",
    "TaskInfeasible",
]


class ScenarioError(RipOptError, ValueError):
    """A scenario (TOML file or built-in) is malformed; the message names the offending entry."""


class GeometryError(RipOptError, ValueError):
    """A geometric input is invalid (degenerate polygon, non-finite coordinates, wrong shape)."""


class BeliefError(RipOptError, ValueError):
    """A belief or measurement is invalid (non-finite, not symmetric positive definite, wrong shape)."""


class ParameterError(RipOptError, ValueError):
    """A parameter table holds an unknown key or an out-of-range value."""


class LTLSyntaxError(RipOptError, ValueError):
    """An LTL formula does not parse; carries the column (1-based) where parsing failed."""

    def __init__(self, message: str, formula: str, column: int) -> None:
        self.formula = formula
        self.column = column
        pointer = " " * (column - 1) + "^"
        super().__init__(f"{message} at column {column}\n  {formula}\n  {pointer}")


class TaskError(RipOptError, ValueError):
    """An LTL task is not admissible for the robot (uses X, unknown names, non-action atoms)."""


class AutomatonTooLarge(RipOptError, ValueError):
    """The explicit Büchi automaton of a formula would exceed the translator's size limit; the message
    says how large it grew and what to use instead (a smaller formula, or the lazy controller)."""


class TaskInfeasible(RipOptError):
    """No sequence of manipulation actions is left that satisfies the task; the message says why."""


class PlanningError(RipOptError):
    """A planner was called with inputs it cannot work with (e.g. a start outside free space)."""


class OutputError(RipOptError, ValueError):
    """An output file cannot be written: its folder is missing, its format unknown, or writing failed."""
