"""The team layer of the symbolic controller: one task, several robots, actions that run at once.

See docs/concepts/teams.md.  Pure: imports nothing of rip_opt outside :mod:`rip_opt.symbolic` and
:mod:`rip_opt.errors`.

Atoms.  A team task uses the atoms of a robot's task, ``grasp(o)`` and ``release(o, r)`` (whichever robot
does it), and their *robot-qualified* forms ``grasp(o)@r1`` and ``release(o, r)@r2`` (done by that robot).
When robot ``k`` completes action ``a`` the team's word gets the letter

    σ(a, k) = {a, a@k}

(the plain atom and the qualified one), so ``F grasp(m1)`` is satisfied by any robot's grasp and
``F grasp(m1)@r2`` only by robot ``r2``'s.  The team's word is the sequence of completed actions ordered by
completion time (a put-down outside every region writes the empty letter ``∅``).

Team product.  Nodes ``(q, H)``: an automaton state ``q`` and the holdings ``H = (h_1 … h_n)`` of the
robots' grippers.  Robot ``k`` may grasp ``o`` when ``h_k`` is empty and no robot holds ``o``, and release
``h_k`` in any region.  Goals: nodes whose ``q`` accepts ``∅^ω`` (the team stops), or a strongly connected
part of the reachable product whose internal edges take every acceptance mark (a recurrence).  A node set
``(S, H)`` is *viable* when some ``q ∈ S`` reaches a goal from ``(q, H)``.

Concurrency.  The robots run actions ``A = {(k_1, a_1) … (k_m, a_m)}`` at once only when every order in
which they could complete keeps the task satisfiable: for every permutation ``π`` of ``A`` and every
prefix of it (an action may also fail, and then writes nothing), the state set read from the tracked
``S`` along ``σ(π_1) σ(π_2) …`` stays non-empty and viable with the holdings then
(:meth:`TeamController.admits`).  So whatever the completion times, the team's word keeps a continuation
in the task's language.

Allocation.  ``d(S, H)`` is the length of a shortest team word to an idle-accepting node (A*, with the
lazy automaton's lower bound as the heuristic).  :meth:`TeamController.allocate` is a greedy auction:
among the idle robots' admitted actions that lower the worst ``d`` over all completion orders of the
running set, it gives the one with the least estimated finish time (the caller's estimate: travel and
planning) to its robot, and repeats until no idle robot has such an action.  Minimising the finish time
of every next action is the usual greedy bound on the makespan.

Failures.  A failed action is banned for that robot at the node where it failed (as in the single-robot
controller); another robot may take it.  When no allocation is left and nothing runs, the team is stuck:
:class:`~rip_opt.errors.TaskInfeasible` with the failures.
"""

from __future__ import annotations

import heapq
import itertools
import re
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, replace

from rip_opt.errors import TaskError, TaskInfeasible
from rip_opt.symbolic.actions import _IDENT, Action, Admission
from rip_opt.symbolic.ast import Atom, Binary, Formula, Unary, atoms_of, uses_next
from rip_opt.symbolic.buchi import BuchiAutomaton
from rip_opt.symbolic.parser import parse_ltl
from rip_opt.symbolic.sccs import nontrivial_components, strongly_connected_components

Letter = frozenset[str]
Holdings = tuple[str | None, ...]
TeamNode = tuple[Hashable, Holdings]

DEFAULT_TEAM_NODE_LIMIT = 200_000
"""Most team-product nodes one viability or distance search may visit (:class:`~rip_opt.errors.TaskError` past it)."""

_QUALIFIED = re.compile(r"(grasp|release)\s*\(([^()]*)\)\s*@\s*([A-Za-z_][A-Za-z0-9_]*)?")
_ACTION_AT = re.compile(r"^(grasp\([A-Za-z_][A-Za-z0-9_]*\)|release\([A-Za-z_][A-Za-z0-9_]*, [A-Za-z_][A-Za-z0-9_]*\))"
                        r"@([A-Za-z_][A-Za-z0-9_]*)$")


@dataclass(frozen=True, order=True)
class TeamAction:
    """Action ``action`` done by robot ``robot`` (a robot name)."""

    robot: str
    action: Action

    @property
    def letter(self) -> Letter:
        """``σ(a, k) = {a, a@k}``: the letter the team's word gets when the action completes."""
        return team_letter(self.action, self.robot)

    def __str__(self) -> str:
        return f"{self.action}@{self.robot}"


def team_letter(action: Action, robot: str) -> Letter:
    """The letter ``{a, a@robot}`` robot ``robot`` writes by completing ``action``."""
    return frozenset({action.atom, f"{action.atom}@{robot}"})


def split_atom(atom: str) -> tuple[Action, str | None] | None:
    """``(action, robot)`` of a plain (robot None) or robot-qualified atom string; None for other atoms."""
    match = _ACTION_AT.match(atom)
    if match:
        action = Action.from_atom(match.group(1))
        return None if action is None else (action, match.group(2))
    action = Action.from_atom(atom)
    return None if action is None else (action, None)


def _rename(node: Formula, names: dict[str, str]) -> Formula:
    """``node`` with every atom named in ``names`` renamed (the parser bounds the depth)."""
    if isinstance(node, Atom):
        return Atom(names.get(node.name, node.name))
    if isinstance(node, Unary):
        return replace(node, operand=_rename(node.operand, names))
    if isinstance(node, Binary):
        return replace(node, left=_rename(node.left, names), right=_rename(node.right, names))
    return node


def parse_team_task(text: str, robots: Sequence[str]) -> Formula:
    """Parse a team task: the task syntax (docs/concepts/symbolic-controller.md#task-syntax) plus the
    robot-qualified atoms ``grasp(o)@r`` and ``release(o, ℓ)@r`` (docs/concepts/teams.md#atoms).

    The qualified atom's string is canonical, ``release(o, ℓ)@r`` with one space after the comma.

    Parameters
    ----------
    text : str
        The task.
    robots : sequence of str
        The team's robot names.

    Returns
    -------
    Formula
        The syntax tree; qualified atoms are :class:`~rip_opt.symbolic.ast.Atom` values named ``a@r``.

    Raises
    ------
    TaskError
        For a qualified atom naming a robot not in ``robots``, or ``@`` without a robot name.
    LTLSyntaxError
        For text the task syntax does not read.
    """
    if not isinstance(text, str):
        raise TaskError(f"the task must be an LTL formula string, got {type(text).__name__}")
    team = tuple(robots)
    placeholders: dict[str, str] = {}
    problems: list[str] = []

    def swap(match: re.Match[str]) -> str:
        predicate, args, robot = match.group(1), match.group(2), match.group(3)
        column = match.start() + 1
        if robot is None:
            problems.append(f"'@' at column {match.end()} needs a robot name ({', '.join(team)})")
            return match.group(0)
        if robot not in team:
            problems.append(f"{match.group(0)!r} at column {column} names unknown robot {robot!r} "
                            f"(robots: {', '.join(team)})")
        inner = parse_ltl(f"{predicate}({args})")
        if not isinstance(inner, Atom):
            raise TaskError(f"{match.group(0)!r} is not an action atom")
        key = f"team_atom_{len(placeholders)}_"
        placeholders[key] = f"{inner.name}@{robot}"
        return key

    rewritten = _QUALIFIED.sub(swap, text)
    if problems:
        raise TaskError(f"task {text!r} is not admissible: " + "; ".join(problems))
    if "@" in rewritten:
        column = rewritten.index("@") + 1
        raise TaskError(f"task {text!r}: '@' must follow an action atom, as in grasp(o)@r1 (near column {column})")
    clash = [key for key in placeholders if key in atoms_of(parse_ltl(_QUALIFIED.sub("true", text)))]
    if clash:
        raise TaskError(f"task {text!r} uses the reserved atom name(s) {clash}")
    return _rename(parse_ltl(rewritten), placeholders)


class _ExplicitSteps:
    """The explicit Büchi automaton as team steps: ``succ(q, σ) -> [(q', mark)]``, one acceptance mark."""

    def __init__(self, automaton: BuchiAutomaton) -> None:
        self.automaton = automaton
        self.initial: frozenset[Hashable] = frozenset({automaton.initial})
        self.full = 1
        self._idle = self._idle_states()
        self._succ: dict[tuple[Hashable, Letter], list[tuple[Hashable, int]]] = {}

    def _idle_states(self) -> frozenset[int]:
        graph = self.automaton.graph
        nodes = sorted(graph.nodes)
        index = {q: i for i, q in enumerate(nodes)}
        empty: Letter = frozenset()
        succ = [[index[t] for t in graph.successors(q) if graph.edges[q, t]["guard"].satisfied_by(empty)]
                for q in nodes]
        component = strongly_connected_components(succ)
        cyclic = nontrivial_components(succ, component)
        reach = {i for i, q in enumerate(nodes) if q in self.automaton.accepting and component[i] in cyclic}
        changed = True
        while changed:
            changed = False
            for i in range(len(nodes)):
                if i not in reach and any(j in reach for j in succ[i]):
                    reach.add(i)
                    changed = True
        return frozenset(nodes[i] for i in reach)

    def succ(self, state: Hashable, letter: Letter) -> list[tuple[Hashable, int]]:
        key = (state, letter)
        found = self._succ.get(key)
        if found is None:
            accepting = self.automaton.accepting
            found = self._succ[key] = [(t, int(t in accepting)) for t in self.automaton.successors(state, letter)]  # type: ignore[arg-type]
        return found

    def idle(self, state: Hashable) -> bool:
        return state in self._idle

    def bound(self, state: Hashable) -> float:
        return 0.0


class _LazySteps:
    """The lazy product's automaton (:mod:`rip_opt.symbolic.lazy`) as team steps, its marks as acceptance."""

    def __init__(self, formula: Formula, scale: float) -> None:
        from rip_opt.symbolic.lazy import LazyProduct

        self.product = LazyProduct(formula, (), set())
        self.initial: frozenset[Hashable] = frozenset(self.product.initial)
        self.full = self.product.full
        self._scale = scale

    def succ(self, state: Hashable, letter: Letter) -> list[tuple[Hashable, int]]:
        return list(self.product.successors(state, letter))  # type: ignore[arg-type]

    def idle(self, state: Hashable) -> bool:
        return self.product.idle_accepting(state)  # type: ignore[arg-type]

    def bound(self, state: Hashable) -> float:
        total = 0.0
        for component, conf in zip(self.product.components, state, strict=True):  # type: ignore[call-overload]
            d = component.distance(conf)[0]
            total += d if d != float("inf") else 4.0  # a guide only: never prunes
        return total * self._scale


@dataclass(frozen=True)
class Witness:
    """Evidence that a node set is viable: the team word ``letters`` (each robot's action letters) that
    leads from it to an idle-accepting node, or ``lasso`` True when only a recurrence is left (found on the
    explored product, no word given)."""

    letters: tuple[Letter, ...]
    steps: tuple[TeamAction, ...]
    lasso: bool = False


class TeamController:
    """One task for a team of robots (module docstring): tracks the team's word, admits concurrent actions
    and allocates them.

    Parameters
    ----------
    task : str
        The team task (plain and robot-qualified atoms, :func:`parse_team_task`).
    objects, regions, robots : sequence of str
        The scenario's objects, regions and the team's robot names.
    node_limit : int
        Most product nodes one search may visit.

    Raises
    ------
    TaskError
        For an inadmissible task (unknown object, region or robot; ``X``; a non-action atom).
    TaskInfeasible
        When no team word satisfies the task.
    """

    def __init__(self, task: str, objects: Sequence[str], regions: Sequence[str], robots: Sequence[str],
                 node_limit: int = DEFAULT_TEAM_NODE_LIMIT) -> None:
        self.objects = _names(objects, "objects")
        self.regions = _names(regions, "regions")
        self.robots = _names(robots, "robots")
        if not self.robots:
            raise TaskError("a team needs at least one robot")
        self.task = task
        self.formula = parse_team_task(task, self.robots)
        self._check_atoms()
        self.node_limit = node_limit
        self.steps: _ExplicitSteps | _LazySteps = self._automaton()
        self.states: frozenset[Hashable] = self.steps.initial
        self.holdings: Holdings = tuple(None for _ in self.robots)
        self.running: dict[str, Action] = {}
        self.word: list[Letter] = []
        self.completed: list[TeamAction] = []
        self.failures: list[tuple[TeamAction, str]] = []
        self._banned: set[tuple[Hashable, Holdings, str, Action]] = set()
        self._distance: dict[tuple[frozenset[Hashable], Holdings], Witness | None] = {}
        self._within: dict[tuple[frozenset[Hashable], Holdings, float], bool] = {}
        if self.witness(self.states, self.holdings) is None:
            raise TaskInfeasible(f"task {task!r} cannot be satisfied by the team {', '.join(self.robots)}: no team "
                                 "word reaches an accepting cycle or an idle-accepting state")

    # ------------------------------------------------------------------ set-up
    def _check_atoms(self) -> None:
        if uses_next(self.formula):
            raise TaskError(f"task {self.task!r} uses the next operator X, which tasks exclude; rewrite it with "
                            "F, G, U or R")
        problems = []
        for atom in sorted(atoms_of(self.formula)):
            parts = split_atom(atom)
            if parts is None:
                problems.append(f"{atom!r} is not an action predicate (use grasp(object), release(object, region) "
                                "or either followed by @robot)")
                continue
            action, _ = parts
            if action.obj not in self.objects:
                problems.append(f"{atom!r} names unknown object {action.obj!r} (objects: {', '.join(self.objects)})")
            if action.region is not None and action.region not in self.regions:
                problems.append(f"{atom!r} names unknown region {action.region!r} "
                                f"(regions: {', '.join(self.regions)})")
        if problems:
            raise TaskError(f"task {self.task!r} is not admissible: " + "; ".join(problems))

    def _automaton(self) -> _ExplicitSteps | _LazySteps:
        from rip_opt.symbolic.controller import EXPLICIT_MAX_TEMPORAL, _tree_stats
        from rip_opt.symbolic.translation import translate

        qualified = any("@" in a for a in atoms_of(self.formula))
        if _tree_stats(self.formula)[2] <= EXPLICIT_MAX_TEMPORAL:
            return _ExplicitSteps(translate(self.formula))
        return _LazySteps(self.formula, 0.5 if qualified else 1.0)  # a letter holds a ∧ a@k: two atoms

    # ------------------------------------------------------------------ the product
    def moves(self, holdings: Holdings, robot: int) -> list[Action]:
        """The actions robot ``robot`` (index) may start with the team holding ``holdings``."""
        held = holdings[robot]
        if held is None:
            taken = {h for h in holdings if h is not None}
            return [Action("grasp", o) for o in self.objects if o not in taken]
        return [Action("release", held, r) for r in self.regions]

    def _edges(self, node: TeamNode) -> list[tuple[TeamAction, Letter, TeamNode, int]]:
        state, holdings = node
        out: list[tuple[TeamAction, Letter, TeamNode, int]] = []
        for k, robot in enumerate(self.robots):
            for action in self.moves(holdings, k):
                if (state, holdings, robot, action) in self._banned:
                    continue
                letter = team_letter(action, robot)
                after = _hold(holdings, k, action)
                done = TeamAction(robot, action)
                out.extend((done, letter, (t, after), m) for t, m in self.steps.succ(state, letter))
        return out

    def witness(self, states: frozenset[Hashable], holdings: Holdings) -> Witness | None:
        """A shortest team word from ``(S, H)`` to an idle-accepting node (A*), a recurrence if only that is
        left (``lasso`` True), or None when ``(S, H)`` is not viable.  Memoised."""
        key = (states, holdings)
        if key in self._distance:
            return self._distance[key]
        found = self._search(states, holdings)
        self._distance[key] = found
        return found

    def within(self, states: frozenset[Hashable], holdings: Holdings, limit: float) -> bool:
        """Whether a team word of at most ``limit`` letters leads from ``(S, H)`` to an idle-accepting node
        (A* pruned at ``f > limit``; the bound of the lazy automaton is a lower bound).  Memoised."""
        if limit < 0:
            return False
        key = (states, holdings, limit)
        found = self._within.get(key)
        if found is None:
            known = self._distance.get((states, holdings))
            if known is not None and not known.lasso:
                found = len(known.letters) <= limit
            else:
                witness = self._search(states, holdings, limit)
                found = witness is not None and not witness.lasso
            self._within[key] = found
        return found

    def _search(self, states: frozenset[Hashable], holdings: Holdings, limit: float = float("inf")) -> Witness | None:
        if not states:
            return None
        counter = itertools.count()
        best: dict[TeamNode, int] = {}
        parent: dict[TeamNode, tuple[TeamNode, TeamAction, Letter] | None] = {}
        heap: list[tuple[float, int, int, TeamNode]] = []
        for s in sorted(states, key=repr):
            node = (s, holdings)
            best[node] = 0
            parent[node] = None
            heapq.heappush(heap, (self.steps.bound(s), 0, next(counter), node))  # ties: deeper first
        edges: dict[TeamNode, list[tuple[TeamNode, int]]] = {}
        while heap:
            _, minus_g, _, node = heapq.heappop(heap)
            g = -minus_g
            if g > best.get(node, g):
                continue
            if self.steps.idle(node[0]):
                steps: list[TeamAction] = []
                letters: list[Letter] = []
                at: TeamNode | None = node
                while at is not None and parent[at] is not None:
                    before, team_action, letter = parent[at]  # type: ignore[misc]
                    steps.append(team_action)
                    letters.append(letter)
                    at = before
                return Witness(tuple(reversed(letters)), tuple(reversed(steps)))
            out = edges.setdefault(node, [])
            for team_action, letter, nxt, mark in self._edges(node):
                out.append((nxt, mark))
                if g + 1 + self.steps.bound(nxt[0]) > limit:
                    continue
                if nxt not in best or g + 1 < best[nxt]:
                    best[nxt] = g + 1
                    parent[nxt] = (node, team_action, letter)
                    heapq.heappush(heap, (g + 1 + self.steps.bound(nxt[0]), -(g + 1), next(counter), nxt))
            if len(best) > self.node_limit:
                raise TaskError(f"task {self.task!r}: the team product grew past {self.node_limit} nodes; "
                                "split the task or use fewer robots")
        if limit != float("inf"):
            return None
        return Witness((), (), lasso=True) if self._recurrence(edges) else None

    def _recurrence(self, edges: dict[TeamNode, list[tuple[TeamNode, int]]]) -> bool:
        """Whether the explored (whole reachable) product holds a cycle that takes every acceptance mark."""
        nodes = list(edges)
        index = {n: i for i, n in enumerate(nodes)}
        succ = [[index[t] for t, _ in edges[n] if t in index] for n in nodes]
        component = strongly_connected_components(succ)
        marks: dict[int, int] = {}
        for n in nodes:
            c = component[index[n]]
            for t, m in edges[n]:
                if t in index and component[index[t]] == c:
                    marks[c] = marks.get(c, 0) | m | (1 << 62)  # bit 62: the part holds an internal edge
        full = self.steps.full
        return any(m >> 62 and (m & full) == full for m in marks.values())

    def viable(self, states: frozenset[Hashable], holdings: Holdings) -> bool:
        """Whether some ``q ∈ S`` still reaches a goal from ``(q, H)`` in the team product."""
        return self.witness(states, holdings) is not None

    def read(self, states: frozenset[Hashable], letter: Letter) -> frozenset[Hashable]:
        """``{q' | q ∈ S, q →σ q'}``."""
        return frozenset(t for s in states for t, _ in self.steps.succ(s, letter))

    # ------------------------------------------------------------------ concurrency
    def _apply(self, states: frozenset[Hashable], holdings: Holdings,
               order: Sequence[TeamAction]) -> tuple[frozenset[Hashable], Holdings, str]:
        """States and holdings after ``order`` completes (reason non-empty when the gripper refuses one)."""
        for team_action in order:
            k = self.robots.index(team_action.robot)
            if team_action.action not in self.moves(holdings, k):
                return frozenset(), holdings, f"{team_action} cannot complete with the grippers holding {holdings}"
            states = self.read(states, team_action.letter)
            holdings = _hold(holdings, k, team_action.action)
        return states, holdings, ""

    def admits(self, actions: Sequence[TeamAction]) -> Admission:
        """Whether ``actions`` (one per robot) may run at once from the tracked states (module docstring):
        every prefix of every completion order keeps the task satisfiable.  Nothing is changed."""
        robots = [a.robot for a in actions]
        if len(set(robots)) != len(robots):
            return Admission(False, "a robot runs one action at a time")
        for order in itertools.permutations(actions):
            for length in range(1, len(order) + 1):
                states, holdings, refusal = self._apply(self.states, self.holdings, order[:length])
                text = " then ".join(str(a) for a in order[:length])
                if refusal:
                    return Admission(False, refusal)
                if not states:
                    return Admission(False, f"completing {text} is forbidden by the task")
                if not self.viable(states, holdings):
                    return Admission(False, f"after {text} the task can no longer be satisfied")
        return Admission(True)

    def admits_private(self, robot: str, moves: Sequence[Action | None]) -> Admission:
        """Whether robot ``robot`` may do ``moves`` (its own steps outside the allocation, Fix mode; None is a
        put-down outside every region, the empty letter) while its teammates' actions run: the moves are read
        after every prefix of every completion order of the teammates' running actions, and before them, and
        the task must stay satisfiable after each.  Nothing is changed."""
        k = self._robot(robot)
        others = [TeamAction(r, a) for r, a in self.running.items() if r != robot]
        orders = {(): None, **{tuple(p[:n]): None for p in itertools.permutations(others)
                               for n in range(1, len(p) + 1)}}
        for before in orders:
            for first in (True, False):
                states, holdings, refusal = (self.states, self.holdings, "")
                if first:
                    states, holdings, refusal = self._apply(states, holdings, before)
                if refusal:
                    continue  # that teammate order cannot happen
                for move in moves:
                    held = holdings[k]
                    if move is None:
                        if held is None:
                            return Admission(False, f"{robot} holds nothing to put down")
                        states = self.read(states, frozenset())
                        holdings = _hold(holdings, k, Action("release", held, "outside"))
                    else:
                        if move not in self.moves(holdings, k):
                            return Admission(False, f"{move}@{robot} is not possible with the grippers holding "
                                                    f"{holdings} (a teammate may hold the object)")
                        states = self.read(states, team_letter(move, robot))
                        holdings = _hold(holdings, k, move)
                    if not states:
                        return Admission(False, f"{move or 'a put-down outside every region'} by {robot} is "
                                                "forbidden by the task")
                if not first:
                    states, holdings, refusal = self._apply(states, holdings, before)
                    if refusal:
                        continue
                if not self.viable(states, holdings):
                    return Admission(False, f"after these steps of {robot} the task can no longer be satisfied")
        return Admission(True)

    def worst_distance(self, actions: Sequence[TeamAction]) -> float:
        """The largest ``d`` over every completion order of ``actions`` (inf when one is not viable)."""
        worst = 0.0
        for order in itertools.permutations(actions):
            states, holdings, refusal = self._apply(self.states, self.holdings, order)
            found = None if refusal else self.witness(states, holdings)
            if found is None:
                return float("inf")
            worst = max(worst, float(len(found.letters)) if not found.lasso else float("inf"))
        return worst

    def _progress(self, actions: Sequence[TeamAction], limit: float) -> bool:
        """Whether every completion order of ``actions`` ends within ``limit`` letters of an idle goal."""
        for order in itertools.permutations(actions):
            states, holdings, refusal = self._apply(self.states, self.holdings, order)
            if refusal or not self.within(states, holdings, limit):
                return False
        return True

    def allocate(self, idle: Sequence[str], estimate: Callable[[str, Action], float]) -> list[TeamAction]:
        """Greedy auction (module docstring): the actions to start now, each for one of the ``idle`` robots.

        ``estimate(robot, action)`` is the caller's estimate of the time robot ``robot`` needs to finish
        ``action`` (travel plus planning).  The chosen actions join :attr:`running`.
        """
        chosen: list[TeamAction] = []
        free = [r for r in self.robots if r in set(idle) and r not in self.running]
        while free:
            running = [TeamAction(r, a) for r, a in self.running.items()]
            base = self.worst_distance(running)
            best: tuple[float, float, TeamAction] | None = None
            busy = {a.obj for a in self.running.values()}
            for robot in free:
                k = self.robots.index(robot)
                for action in self.moves(self.holdings, k):
                    if action.kind == "grasp" and action.obj in busy:
                        continue
                    if any((s, self.holdings, robot, action) in self._banned for s in self.states):
                        continue
                    candidate = TeamAction(robot, action)
                    if not self._progress([*running, candidate], base - 1):
                        continue
                    if not self.admits([*running, candidate]).ok:
                        continue
                    after = self.worst_distance([*running, candidate])
                    key = (float(estimate(robot, action)), after, candidate)
                    if best is None or key < best:
                        best = key
            if best is None:
                break
            pick = best[2]
            self.running[pick.robot] = pick.action
            chosen.append(pick)
            free.remove(pick.robot)
        return chosen

    # ------------------------------------------------------------------ execution
    def complete(self, robot: str, action: Action, planned: bool = True) -> None:
        """Robot ``robot`` completed ``action``: the team's word gets ``{a, a@robot}``.

        ``planned`` False: a step outside the allocation (Fix mode) — the robot's running action stays.
        Raises :class:`TaskInfeasible` when the word leaves no run of the task's automaton.
        """
        k = self._robot(robot)
        if action not in self.moves(self.holdings, k):
            raise TaskError(f"{action}@{robot} cannot have completed with the grippers holding {self.holdings}")
        if planned:
            self.running.pop(robot, None)
        letter = team_letter(action, robot)
        self.word.append(letter)
        self.completed.append(TeamAction(robot, action))
        self.states = self.read(self.states, letter)
        self.holdings = _hold(self.holdings, k, action)
        if not self.states:
            raise TaskInfeasible(f"task {self.task!r} is violated by the team's word: no automaton run is left")

    def put_down(self, robot: str, region: str | None, planned: bool = False) -> None:
        """Robot ``robot`` put its object down outside the plan: in ``region`` (the release letter) or outside
        every region (the empty letter).  ``planned`` True ends the robot's running action."""
        k = self._robot(robot)
        held = self.holdings[k]
        if held is None:
            raise TaskError(f"robot {robot} holds nothing to put down")
        if region is not None:
            self.complete(robot, Action("release", held, region), planned)
            return
        if planned:
            self.running.pop(robot, None)
        self.word.append(frozenset())
        self.states = self.read(self.states, frozenset())
        self.holdings = _hold(self.holdings, k, Action("release", held, "outside"))
        if not self.states:
            raise TaskInfeasible(f"task {self.task!r}: putting {held} down outside every region is forbidden")

    def fail(self, robot: str, action: Action, reason: str) -> None:
        """Robot ``robot``'s ``action`` failed: banned for that robot at the tracked node; others may take it."""
        self._robot(robot)
        self.running.pop(robot, None)
        self.failures.append((TeamAction(robot, action), reason))
        for s in self.states:
            self._banned.add((s, self.holdings, robot, action))
        self._distance.clear()
        self._within.clear()

    def accepts(self, word: Sequence[Letter]) -> bool:
        """Whether the automaton accepts ``word · ∅^ω`` (read letter by letter from the initial states: a second
        reading of the word, independent of the tracked state)."""
        states = self.steps.initial
        for letter in word:
            states = self.read(states, frozenset(letter))
        return any(self.steps.idle(s) for s in states)

    def satisfied(self) -> bool:
        """Whether the team may stop: nothing runs and the word so far followed by ``∅^ω`` is accepted."""
        return not self.running and any(self.steps.idle(s) for s in self.states)

    def stuck_reason(self) -> str:
        """Why nothing can be allocated (for the typed failure)."""
        failures = "; ".join(f"{a} failed: {why}" for a, why in self.failures) or "no failures"
        return (f"task {self.task!r} cannot be finished by the team from its state (holding {self.holdings}): "
                f"{failures}")

    def _robot(self, robot: str) -> int:
        if robot not in self.robots:
            raise TaskError(f"unknown robot {robot!r} (robots: {', '.join(self.robots)})")
        return self.robots.index(robot)


def _hold(holdings: Holdings, k: int, action: Action) -> Holdings:
    after = list(holdings)
    after[k] = action.obj if action.kind == "grasp" else None
    return tuple(after)


def _names(names: Sequence[str], what: str) -> tuple[str, ...]:
    if isinstance(names, str) or not all(isinstance(n, str) for n in names):
        raise TaskError(f"{what} must be a sequence of name strings, got {names!r}")
    bad = [n for n in names if not _IDENT.match(n)]
    if bad:
        raise TaskError(f"{what} names must be identifiers (letters, digits, _): {bad}")
    if len(set(names)) != len(names):
        raise TaskError(f"{what} names must be unique: {list(names)}")
    return tuple(names)
