"""What the robot records of its own mission: statuses, actions, planner calls, replans, Fix moves, the word.

These are the agent's records (docs/concepts/agent-and-worlds.md#the-agent): everything here is known to the
robot without reading the truth.  A world's audit (collisions, true positions) and the combined
:class:`~rip_opt.sim.result.MissionResult` live in :mod:`rip_opt.sim`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rip_opt.agent.outcome import Estimate

if TYPE_CHECKING:  # annotations only: importing the records loads neither the filter nor the planner
    from rip_opt.formulations.cbf_qp import FilterStatus
    from rip_opt.informative.plan import PlanStatus


class MissionStatus(str, enum.Enum):
    """How a mission ended (``MissionResult.status``); a ``str`` so ``status == "success"`` works.

    ``SUCCESS`` requires the automaton to accept the executed word and no collision; ``INFEASIBLE``:
    the symbolic controller has no plan left (every failure is listed in the reason); ``COLLISION``:
    the robot or the carried object had negative clearance (``MissionResult.collision`` says where and
    when); ``TIMEOUT``: the simulated-time limit; ``ABORTED``: the robot ended in a state the symbolic
    controller cannot know (e.g. it lost its object); ``INVALID_TASK`` / ``INVALID_SCENARIO``: bad
    input; ``WORD_REJECTED``: the controller's plan is done but its automaton does not accept the
    executed word (a guard against bookkeeping errors: never expected); ``DEADLOCK``: a team's robots blocked
    each other (no progress) and no other allocation was left (docs/concepts/teams.md#deadlocks); ``ERROR``: an
    internal error.
    """

    SUCCESS = "success"
    INFEASIBLE = "infeasible"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    ABORTED = "aborted"
    INVALID_TASK = "invalid_task"
    INVALID_SCENARIO = "invalid_scenario"
    WORD_REJECTED = "word_rejected"
    DEADLOCK = "deadlock"
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


class ActionKind(str, enum.Enum):
    """Kind of an executed action: the symbolic ``grasp``/``release`` and Fix mode's put-down."""

    GRASP = "grasp"
    RELEASE = "release"
    DISASSEMBLE = "disassemble"

    def __str__(self) -> str:
        return self.value


class ReplanCondition(str, enum.Enum):
    """Why the informative planner was asked again (paper §VI-B (i)–(iii), plus our own
    ``UNREACHABLE_WAYPOINT``: the reactive controller made no progress toward ``w(k)``)."""

    UNCERTAINTY = "uncertainty"
    MEAN_SHIFT = "mean_shift"
    INVALID_WAYPOINT = "invalid_waypoint"
    UNREACHABLE_WAYPOINT = "unreachable_waypoint"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class ReplanEvent:
    """The reactive layer asked the informative planner again.

    ``condition`` is the paper's (i) ``"uncertainty"``, (ii) ``"mean_shift"`` or (iii) ``"invalid_waypoint"``,
    or ``"unreachable_waypoint"`` (our addition: the reactive controller made no progress toward ``w(k)``).
    """

    time: float
    object: str
    condition: ReplanCondition
    waypoint_index: int
    position: tuple[float, float]
    detail: str


@dataclass(frozen=True)
class FixEvent:
    """Fix mode: ``blocker`` was moved from ``start`` to ``destination`` so ``blocked_action`` could go on."""

    time: float
    blocked_action: str
    blocker: str
    start: tuple[float, float]
    destination: tuple[float, float]
    reason: str


@dataclass(frozen=True)
class WordLetter:
    """One letter of the executed word: the atoms true when the action at ``action_index`` finished at
    ``time`` (``{grasp(o)}``, ``{release(o, r)}``, or ``∅`` for a put-down outside every region);
    ``fix`` marks Fix-mode steps."""

    time: float
    letter: frozenset[str]
    action_index: int
    fix: bool = False

    def __str__(self) -> str:
        return "{" + ", ".join(sorted(self.letter)) + "}" if self.letter else "∅"


@dataclass(frozen=True)
class BrakeEvent:
    """The safety filter's answer was refused (failed, non-finite or out of bounds) and the robot braked."""

    time: float
    position: tuple[float, float]
    filter_status: FilterStatus


@dataclass(frozen=True)
class PlanRecord:
    """One call of the informative planner (and its refinement) during a grasp."""

    time: float
    object: str
    status: PlanStatus
    source: str
    n_waypoints: int
    tree_cost: float
    final_cost: float
    tree_time: float
    refine_status: str
    refine_time: float
    iterations: int
    nodes: int


@dataclass(frozen=True)
class ActionRecord:
    """One manipulation action as executed: symbolic actions and Fix mode's ``disassemble`` alike.

    A grasp carries ``det_at_grasp`` and ``estimate_at_grasp`` (the robot's estimate when it closed the
    gripper or gave up there); ``truth_in_3sigma`` is filled by a world's audit that knows the truth
    (whether the true centre lay in the estimate's 3-σ ellipse), None where none did."""

    index: int
    atom: str
    kind: ActionKind
    object: str
    region: str | None
    start_time: float
    end_time: float
    success: bool
    reason: str
    fix: bool = False
    replans: tuple[ReplanEvent, ...] = ()
    plans: tuple[PlanRecord, ...] = ()
    det_at_grasp: float | None = None
    truth_in_3sigma: bool | None = None
    estimate_at_grasp: Estimate | None = None


@dataclass(frozen=True)
class Pause:
    """A pause: at ``time`` the robot stood still for ``duration`` s of compute while the agent did ``what``
    (the informative planner and its refinement, which the paper runs with the robot stopped; a route; the
    search for a release spot; several joined by ``"; "``)."""

    time: float
    duration: float
    what: str


@dataclass(frozen=True)
class Latency:
    """The compute time of the agent's control periods while moving (wall clock, s): ``periods`` counted,
    the median ``p50``, ``p99`` and ``max``, how many exceeded the ``budget`` (default ``dt / 2``); pauses
    (work done with the robot stopped) are left out and listed on their own."""

    periods: int
    p50: float
    p99: float
    max: float
    budget: float
    over_budget: int

    @classmethod
    def of(cls, samples: list[float], budget: float) -> Latency:
        if not samples:
            return cls(0, 0.0, 0.0, 0.0, budget, 0)
        ordered = sorted(samples)
        n = len(ordered)

        def quantile(q: float) -> float:
            return ordered[min(n - 1, max(0, round(q * (n - 1))))]

        return cls(n, quantile(0.5), quantile(0.99), ordered[-1], budget, sum(1 for x in ordered if x > budget))

    def describe(self) -> str:
        return (f"{self.p50 * 1e3:.2f} ms median, {self.p99 * 1e3:.2f} ms p99, {self.max * 1e3:.1f} ms max over "
                f"{self.periods} periods ({self.over_budget} above the {self.budget * 1e3:.0f} ms budget)")
