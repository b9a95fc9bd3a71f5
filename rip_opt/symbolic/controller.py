"""Symbolic controller: picks manipulation actions on the product of the Büchi automaton and gripper.

Words.  The robot finishes one action at a time, so its word is a sequence of single-action
letters ``{grasp(m1)}``, ``{release(m1, l1)}``, … over *every* action of the scenario (actions the
task does not mention read as "all task atoms false").  An automaton edge is *feasible* iff some
cube of its guard is satisfied by a single-action letter; edges that need two actions at once are
pruned.  After its last action the robot *idles*: the rest of its word is the empty letter ``∅``
forever.  So a plan is a prefix of actions followed either by a cycle of actions repeated forever,
or by idling (an empty cycle), which is allowed exactly from automaton states that accept ``∅^ω``
(e.g. the accepting ``true`` self-loop of a reach task such as ``F(grasp(m1) & F release(m1, l1))``).
The empty letter is never used inside a plan: the robot does not wait between actions.

Product.  Nodes ``(q, h)``: automaton state ``q`` and held object ``h`` (``None`` for an empty
gripper); ``grasp(i)`` needs ``h = None`` and makes ``h = i``; ``release(i, ℓ)`` needs ``h = i`` and
makes ``h = None``.  Goals: ``(q, h)`` with ``q`` accepting on a product cycle (goal cost = length
of the shortest such cycle), or ``q`` accepting ``∅^ω`` (goal cost 0).  The plan minimises

    cost = |prefix| + |cycle|

by a Dijkstra search of cost-to-go backwards from the goals.  (This is the usual prefix–suffix
cost: a recurrence such as ``GF release(m1, l1) & GF release(m1, l2)`` gets a prefix that reaches
the accepting state and then the cycle back to it, even when the prefix repeats the cycle.)

Execution.  The controller tracks the *set* ``S`` of automaton states consistent with the actions
done (``S ← {q' | q ∈ S, q →σ q'}``).  Every executed step is a letter of the task's word, the
planned actions (:meth:`SymbolicController.report_success`) and the steps done outside the plan
alike (:meth:`SymbolicController.execute`, e.g. Fix mode: a grasp is ``{grasp(o)}``, a put-down in
region ``r`` is ``{release(o, r)}``, a put-down outside every region is the empty letter ``∅``).
:meth:`SymbolicController.admits` tells beforehand whether some steps keep the task satisfiable.
``report_failure(a)`` removes action ``a`` at the product
states ``(q, h), q ∈ S`` and replans: first another action reaching the automaton state the failed
action aimed at, then any other plan; when nothing is left it raises
:class:`~rip_opt.errors.TaskInfeasible` listing every failure.
"""

from __future__ import annotations

import enum
import logging
from collections.abc import Sequence
from typing import Any

from rip_opt.errors import AutomatonTooLarge, TaskError, TaskInfeasible
from rip_opt.symbolic.actions import (
    _IDENT,
    Action,
    Admission,
    Failure,
    Node,
    Plan,
    WordStep,
    _gripper_step,
)
from rip_opt.symbolic.ast import Finally, Formula, Globally, Release, Until, atoms_of, uses_next
from rip_opt.symbolic.buchi import BuchiAutomaton
from rip_opt.symbolic.engine import ProductEngine
from rip_opt.symbolic.explicit import ExplicitProduct
from rip_opt.symbolic.lazy import DEFAULT_NODE_LIMIT, LazyEngine, split_conjuncts
from rip_opt.symbolic.parser import parse_ltl
from rip_opt.symbolic.translation import translate

logger = logging.getLogger(__name__)


class AutomatonMethod(str, enum.Enum):
    """How the controller builds the task automaton: ``explicit`` (whole Büchi automaton and product
    up front), ``lazy`` (:mod:`rip_opt.symbolic.lazy`, built as the search reaches it) or ``auto``."""

    AUTO = "auto"
    EXPLICIT = "explicit"
    LAZY = "lazy"


MAX_TASK_SIZE = 1_000
"""Most operators and atoms a task may have (counted in its syntax tree; pick-and-place of 166 objects)."""
MAX_CONJUNCT_DEPTH = 100
"""Deepest nesting allowed inside one top-level conjunct of a task."""
EXPLICIT_MAX_TEMPORAL = 6
"""``auto`` takes the explicit automaton for tasks with at most this many temporal operators."""


def _tree_stats(formula: Formula) -> tuple[int, int, int]:
    """(nodes, depth, temporal operators) of a syntax tree, without recursion."""
    nodes = depth = temporal = 0
    stack = [(formula, 0)]
    while stack:
        node, d = stack.pop()
        nodes += 1
        depth = max(depth, d)
        temporal += isinstance(node, (Finally, Globally, Until, Release))
        stack.extend((kid, d + 1) for kid in node.children())
    return nodes, depth, temporal



class SymbolicController:
    """Chooses the next manipulation action for an LTL task over grasp/release predicates.

    ``task`` is an LTL formula over the atoms ``grasp(o)`` and ``release(o, r)`` with ``o`` in
    ``objects`` and ``r`` in ``regions``; ``X`` is not allowed (docs/concepts/symbolic-controller.md#task-syntax),
    negation is.  Raises
    :class:`~rip_opt.errors.TaskError` for an inadmissible task (also one larger than
    :data:`MAX_TASK_SIZE` operators and atoms, or nesting deeper than :data:`MAX_CONJUNCT_DEPTH`
    inside a top-level conjunct) and :class:`~rip_opt.errors.TaskInfeasible` when no action
    sequence satisfies it.

    ``method`` chooses the automaton: ``explicit`` translates the whole Büchi automaton and plans on
    its whole product (the plan minimises ``|prefix| + |cycle|``); ``lazy`` builds automaton and
    product as the search reaches them (:mod:`rip_opt.symbolic.lazy`; the plan is a shortest one
    that ends by idling when one exists, else the least ``|prefix| + |cycle|``); ``auto`` takes
    ``explicit`` for tasks with at most :data:`EXPLICIT_MAX_TEMPORAL` temporal operators, else
    ``lazy``.  Both read the same language.  ``node_limit`` bounds the lazy searches.

    Loop: ``a = next_action()``; execute; ``report_success(a)`` or ``report_failure(a)``; stop when
    ``is_satisfied(n_cycles)`` or when :class:`TaskInfeasible` is raised.  ``next_action()`` returns
    ``None`` once the task is satisfied by idling.
    """

    def __init__(self, task: str, objects: Sequence[str], regions: Sequence[str],
                 method: AutomatonMethod | str = AutomatonMethod.AUTO,
                 node_limit: int = DEFAULT_NODE_LIMIT) -> None:
        self.objects = self._names(objects, "objects")
        self.regions = self._names(regions, "regions")
        self.task = task
        self.formula = self._admissible(self._parse(task))
        self.method = self._choose(method)
        self.actions: tuple[Action, ...] = tuple(
            [Action("grasp", o) for o in self.objects]
            + [Action("release", o, r) for o in self.objects for r in self.regions]
        )
        self._banned: set[tuple[Any, str | None, Action]] = set()
        self.automaton: BuchiAutomaton | None = None
        self._engine: ProductEngine
        if self.method is AutomatonMethod.EXPLICIT:
            try:
                self.automaton = translate(self.formula)
            except AutomatonTooLarge:
                if AutomatonMethod(method) is not AutomatonMethod.AUTO:
                    raise
                logger.info("explicit automaton too large for %s; using the lazy product", task)
                self.method = AutomatonMethod.LAZY
        if self.automaton is not None:
            self._engine = ExplicitProduct(self.automaton, self.actions, self.objects, self._banned)
        else:
            self._engine = LazyEngine(self.formula, self.actions, self._banned, node_limit)
        self.pruned_edges = self._engine.pruned_edges
        self.failures: list[Failure] = []
        self.states: frozenset[Any] = self._engine.initial
        self.holding: str | None = None
        self.history: list[Action] = []
        self._word: list[frozenset[str]] = []
        self._cycle_start: int | None = None  # word index where the current pass through the cycle began
        self._last_cycle: tuple[int, int] | None = None  # word slice of the last completed cycle
        self.completed_cycles = 0
        self._path: list[tuple[Node, Action]] = []  # planned steps (from node, action)
        self._prefix_length = 0
        self._step = 0
        self._goal: Node | None = None
        self._replan()

    # ----------------------------------------------------------------- validation
    def _parse(self, task: object) -> Formula:
        if not isinstance(task, str):
            raise TaskError(f"the task must be an LTL formula string, got {type(task).__name__}")
        try:
            formula = parse_ltl(task)
        except RecursionError:
            raise TaskError(
                f"the task nests too deeply to be read (at most {MAX_CONJUNCT_DEPTH} levels inside a conjunct)"
            ) from None
        nodes, _, _ = _tree_stats(formula)
        if nodes > MAX_TASK_SIZE:
            raise TaskError(
                f"the task has {nodes} operators and atoms, more than the {MAX_TASK_SIZE} supported; "
                "split it into several smaller tasks"
            )
        deepest = max(_tree_stats(part)[1] for part in split_conjuncts(formula))
        if deepest > MAX_CONJUNCT_DEPTH:
            raise TaskError(
                f"the task nests {deepest} levels deep inside one conjunct, more than the {MAX_CONJUNCT_DEPTH} "
                "supported; flatten it"
            )
        return formula

    def _choose(self, method: AutomatonMethod | str) -> AutomatonMethod:
        try:
            chosen = AutomatonMethod(method)
        except ValueError:
            raise TaskError(
                f"method must be one of {[m.value for m in AutomatonMethod]}, got {method!r}"
            ) from None
        if chosen is not AutomatonMethod.AUTO:
            return chosen
        _, depth, temporal = _tree_stats(self.formula)
        small = temporal <= EXPLICIT_MAX_TEMPORAL and depth <= 2 * MAX_CONJUNCT_DEPTH
        return AutomatonMethod.EXPLICIT if small else AutomatonMethod.LAZY

    @staticmethod
    def _names(names: Sequence[str], what: str) -> tuple[str, ...]:
        if isinstance(names, str) or not all(isinstance(n, str) for n in names):
            raise TaskError(f"{what} must be a sequence of name strings, got {names!r}")
        bad = [n for n in names if not _IDENT.match(n)]
        if bad:
            raise TaskError(f"{what} names must be identifiers (letters, digits, _): {bad}")
        if len(set(names)) != len(names):
            raise TaskError(f"{what} names must be unique: {list(names)}")
        return tuple(names)

    def _admissible(self, formula: Formula) -> Formula:
        if uses_next(formula):
            raise TaskError(
                f"task {self.task!r} uses the next operator X, which tasks exclude (a robot's actions take "
                "unknown time, so 'in the next step' has no meaning); rewrite it with F, G, U or R"
            )
        problems = []
        for atom in sorted(atoms_of(formula)):
            action = Action.from_atom(atom)
            if action is None:
                problems.append(f"{atom!r} is not an action predicate (use grasp(object) or release(object, region))")
                continue
            if action.obj not in self.objects:
                problems.append(f"{atom!r} names unknown object {action.obj!r} (objects: {', '.join(self.objects)})")
            if action.region is not None and action.region not in self.regions:
                problems.append(
                    f"{atom!r} names unknown region {action.region!r} (regions: {', '.join(self.regions)})"
                )
        if problems:
            raise TaskError(f"task {self.task!r} is not admissible: " + "; ".join(problems))
        return formula

    # ----------------------------------------------------------------- planning
    def _target_of(self, index: int) -> Node:
        """The product node planned step ``index`` leads to (the cycle wraps to its start)."""
        if index + 1 < len(self._path):
            return self._path[index + 1][0]
        if len(self._path) > self._prefix_length:
            return self._path[self._prefix_length][0]
        assert self._goal is not None
        return self._goal

    def _current_nodes(self) -> list[Node]:
        return [(q, self.holding) for q in sorted(self.states)]

    def _replan(self, aim: Any = None) -> None:
        """Choose the plan from the current state; prefer first steps into automaton state ``aim``."""
        found = self._engine.plan(self._current_nodes(), aim)
        if found is None:
            raise TaskInfeasible(self._why_infeasible())
        self._path, self._prefix_length, self._goal = found
        self._step = 0
        prefix, cycle = self._path[: self._prefix_length], self._path[self._prefix_length :]
        self._cycle_start = len(self._word) if cycle and not prefix else None
        logger.debug("plan: prefix %s, cycle %s", [str(a) for _, a in prefix], [str(a) for _, a in cycle])

    def _why_infeasible(self) -> str:
        held = "nothing" if self.holding is None else self.holding
        states = ", ".join(str(s) for s in sorted(self.states))
        head = f"task {self.task!r} cannot be satisfied"
        if self.failures:
            reasons = "; ".join(f.describe() for f in self.failures)
            return (
                f"{head} any more: {reasons}; from automaton state(s) {{{states}}} holding {held} "
                "no remaining action sequence reaches an accepting cycle or an idle-accepting state"
            )
        return head + self._engine.why_unsatisfiable()

    # ----------------------------------------------------------------- public interface
    def plan(self) -> Plan:
        """The remaining plan: prefix actions still to do, then the cycle (empty = idle)."""
        steps = [a for _, a in self._path]
        if self._step < self._prefix_length:
            return Plan(tuple(steps[self._step : self._prefix_length]), tuple(steps[self._prefix_length :]))
        cycle = steps[self._prefix_length :]
        offset = self._step - self._prefix_length
        return Plan((), tuple(cycle[offset:] + cycle[:offset]))

    def next_action(self) -> Action | None:
        """The next action of the plan, or None when the task is satisfied by idling."""
        if self._step >= len(self._path):
            return None
        return self._path[self._step][1]

    def _check_action(self, action: Action) -> Action:
        if not isinstance(action, Action) or action not in self.actions:
            raise TaskError(
                f"{action!r} is not an action of this controller (grasp(o) / release(o, r) with o in "
                f"{list(self.objects)} and r in {list(self.regions)})"
            )
        return action

    def report_success(self, action: Action) -> None:
        """Record that ``action`` was executed: advance the tracked automaton states and gripper."""
        action = self._check_action(action)
        allowed, held = _gripper_step(self.holding, action)
        if not allowed:
            holding = "nothing" if self.holding is None else self.holding
            raise TaskError(f"{action} cannot have succeeded while the gripper holds {holding}")
        new_states = self._engine.post(self.states, action.letter)
        planned = self.next_action()
        self.history.append(action)
        self._word.append(action.letter)
        self.holding = held
        if not new_states:
            self.states = new_states
            raise TaskInfeasible(
                f"task {self.task!r} is violated by the executed actions "
                f"{', '.join(str(a) for a in self.history)}: no automaton run is left"
            )
        self.states = new_states
        if planned == action and self._target_of(self._step) in self._current_nodes():
            self._step += 1
            if self._step == self._prefix_length < len(self._path):
                self._cycle_start = len(self._word)  # prefix done: the first pass through the cycle begins
            if self._step == len(self._path) and len(self._path) > self._prefix_length:
                self.completed_cycles += 1  # back at the goal: one more pass through the cycle
                if self._cycle_start is not None:
                    self._last_cycle = (self._cycle_start, len(self._word))
                self._cycle_start = len(self._word)
                self._step = self._prefix_length
        else:
            self._replan()

    def report_failure(self, action: Action) -> None:
        """Record that ``action`` failed now: remove it at the current product states and replan.

        Raises :class:`TaskInfeasible` (listing every failure) when no plan is left.
        """
        action = self._check_action(action)
        aim: int | None = None
        if self._step < len(self._path) and self._path[self._step][1] == action:
            aim = self._target_of(self._step)[0]
        self.failures.append(Failure(action, self.states, self.holding))
        for q in self.states:
            self._banned.add((q, self.holding, action))
        self._engine.refresh()
        try:
            self._replan(aim)
        except TaskInfeasible:
            logger.info("task infeasible after failures: %s", [f.describe() for f in self.failures])
            raise

    def is_satisfied(self, n_cycles: int = 1) -> bool:
        """Whether the actions done satisfy the task: prefix done and ``n_cycles`` cycles completed.

        A plan that ends by idling is satisfied as soon as its prefix is done (whatever
        ``n_cycles``): the robot's word is then the actions done followed by ``∅^ω``.
        """
        if n_cycles < 0:
            raise TaskError(f"n_cycles must be >= 0, got {n_cycles}")
        if self._step < self._prefix_length:
            return False
        if self._step >= len(self._path):  # idle plan with its prefix done
            return True
        return self.completed_cycles >= n_cycles

    # ----------------------------------------------------------------- the executed word
    @property
    def executed_word(self) -> tuple[frozenset[str], ...]:
        """Every executed letter in order: planned actions and steps done outside the plan (Fix)."""
        return tuple(self._word)

    def _post(self, states: frozenset[Any], letter: frozenset[str]) -> frozenset[Any]:
        """``{q' | q ∈ states, q →letter q'}``."""
        return self._engine.post(states, letter)

    def _viable(self, states: frozenset[Any], holding: str | None) -> bool:
        """Whether some product node ``(q, holding)``, ``q ∈ states``, still reaches a goal."""
        return self._engine.viable(states, holding)

    def _step_gripper(self, step: WordStep, holding: str | None) -> None:
        """Check that ``step`` is something the gripper can do while holding ``holding``."""
        if not isinstance(step, WordStep):
            raise TaskError(f"expected a WordStep (letter, holding_after), got {type(step).__name__}")
        if step.holding_after is not None and step.holding_after not in self.objects:
            raise TaskError(f"{step.holding_after!r} is not an object of this controller ({list(self.objects)})")
        held = "nothing" if holding is None else holding
        if not step.letter:
            if step.holding_after not in (None, holding):
                raise TaskError(
                    f"an empty-letter step (a put-down outside every region) cannot leave the gripper holding "
                    f"{step.holding_after} when it held {held}"
                )
            return
        (atom,) = step.letter if len(step.letter) == 1 else (None,)
        action = Action.from_atom(atom) if isinstance(atom, str) else None
        if action is None or action not in self.actions:
            raise TaskError(
                f"the letter {{{', '.join(sorted(map(str, step.letter)))}}} is not one action of this controller "
                f"(grasp(o) / release(o, r) with o in {list(self.objects)} and r in {list(self.regions)})"
            )
        allowed, after = _gripper_step(holding, action)
        if not allowed or after != step.holding_after:
            after_text = "nothing" if step.holding_after is None else step.holding_after
            raise TaskError(f"{action} while holding {held} cannot leave the gripper holding {after_text}")

    @staticmethod
    def _describe(step: WordStep, holding: str | None) -> str:
        if step.letter:
            return ", ".join(sorted(step.letter))
        if holding is not None and step.holding_after is None:
            return f"putting {holding} down outside every region (the empty letter)"
        return "the empty letter"

    def _simulate(self, steps: Sequence[WordStep]) -> tuple[Admission, frozenset[int], str | None]:
        """(admission, tracked states, gripper) after ``steps`` from the current ones."""
        states, holding = self.states, self.holding
        for index, step in enumerate(steps):
            self._step_gripper(step, holding)
            what = self._describe(step, holding)
            states, holding = self._post(states, frozenset(step.letter)), step.holding_after
            if not states:
                where = "" if index == 0 else f" after {', '.join(self._describe(s, None) for s in steps[:index])}"
                return Admission(False, f"{what} is forbidden by the task{where}"), states, holding
        if steps and not self._viable(states, holding):
            what = ", ".join(self._describe(s, None) for s in steps)
            return Admission(False, f"after {what} the task can no longer be satisfied"), states, holding
        return Admission(True, ""), states, holding

    def admits(self, steps: Sequence[WordStep]) -> Admission:
        """Whether doing ``steps`` from the tracked automaton states and gripper keeps the task satisfiable.

        The letters are read from the tracked set ``S`` (``S ← {q' | q ∈ S, q →σ q'}``, the empty
        letter ``∅`` included); the steps are admitted iff ``S`` never becomes empty and, after the
        last step, some node ``(q, h)``, ``q ∈ S``, ``h`` the gripper then, still reaches an
        accepting cycle or an idle-accepting state in the product of single actions (failed actions
        stay banned).  Intermediate steps may pass through gripper states from which no single
        action would continue (e.g. holding a blocker that a later step puts down outside).  Nothing is
        changed.  Raises :class:`TaskError` for a step the gripper cannot do.
        """
        return self._simulate(list(steps))[0]

    def execute(self, step: WordStep) -> None:
        """Advance the tracked automaton states and gripper by a step done outside the plan, and replan.

        Raises :class:`TaskInfeasible` (with the reason of :meth:`admits`) when the step leaves the
        task unsatisfiable; the step is recorded in the word all the same, since it was done.
        """
        admission, states, holding = self._simulate([step])
        self._word.append(frozenset(step.letter))
        action = Action.from_atom(next(iter(step.letter))) if step.letter else None
        if action is not None:
            self.history.append(action)
        self.states, self.holding = states, holding
        if not admission.ok:
            raise TaskInfeasible(f"task {self.task!r}: {admission.reason}")
        self._replan()

    def _accepts(self, prefix: Sequence[frozenset[str]], cycle: Sequence[frozenset[str]]) -> bool:
        return self._engine.accepts(prefix, cycle)

    def word_accepted(self, n_cycles: int = 1) -> bool:
        """Whether the task's automaton accepts the executed word (:attr:`executed_word`) read as a robot run.

        Two readings, either suffices:

        * idling: ``w · ∅^ω`` is accepted, ``w`` the whole executed word (the robot stops after its
          last step) — the reading of tasks satisfied by idling;
        * recurrence: at least ``n_cycles ≥ 1`` passes through a plan cycle were completed, the last
          one being the letters ``w[s:e]``; the letters after ``e`` (a pass in progress) repeat the
          cycle's first letters; and the lasso ``w[:s] · (w[s:e])^ω`` is accepted — the robot goes
          on repeating its last cycle.
        """
        if n_cycles < 0:
            raise TaskError(f"n_cycles must be >= 0, got {n_cycles}")
        word = self._word
        if self._accepts(word, [frozenset()]):
            return True
        if n_cycles < 1 or self.completed_cycles < n_cycles or self._last_cycle is None:
            return False
        start, end = self._last_cycle
        cycle = word[start:end]
        trailing = word[end:]
        if not cycle or any(letter != cycle[i % len(cycle)] for i, letter in enumerate(trailing)):
            return False
        return self._accepts(word[:start], cycle)
