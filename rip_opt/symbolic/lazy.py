"""Task automaton built on demand, and a heuristic search on its product with the gripper.

Components.  The task ``φ`` is split into its top-level conjuncts (iteratively, so a long
conjunction never recurses); conjuncts that share an atom are grouped (union–find), so
``φ = ψ_1 ∧ … ∧ ψ_k`` with pairwise disjoint atom sets ``A_1 … A_k``.  Each group gets the very
weak alternating automaton (VWAA) of its negation normal form
(:func:`rip_opt.symbolic.alternating.build_vwaa`, linear in the formula).

Lazy generalised Büchi automaton of a component (the LTL2BA construction of
:mod:`rip_opt.symbolic.generalized`, on concrete letters instead of symbolic cubes).  A state is a
configuration ``e`` (a set of VWAA states, a bit mask).  For a letter ``σ``

    post(e, σ) = min { (⋃_{q ∈ e} e_q, M) | (α_q, e_q) ∈ δ(q), σ ⊨ α_q }        (post(∅, σ) = {(∅, all)})

with marks ``M``: bit ``j`` (eventuality ``ψ_j``, a ``U``/``F`` state) is set iff ``ψ_j ∉ e'`` or
some ``(β, e'') ∈ δ(ψ_j)`` has ``σ ⊨ β`` and ``e'' ⊆ e' \\ {ψ_j}`` (fulfilled on this step).
``min`` drops ``(e', M)`` when another ``(e'', M'')`` has ``e'' ⊆ e'`` and ``M'' ⊇ M`` (the
on-the-fly dominance of LTL2BA).  Results are memoised per ``(e, σ ∩ A_i)``, so only the
configurations the search reaches are ever built.  A run is accepting iff it takes every mark
infinitely often.

Product.  The task automaton is the synchronous product of the components: a state is the tuple
``(e_1 … e_k)``, each component reads ``σ ∩ A_i``, marks are concatenated.  A single-action letter
holds one atom, so it moves one component with its atom and every other one with ``∅``; the
product is never enumerated, only the tuples the search reaches.

Idle acceptance.  ``e`` accepts ``∅^ω`` iff its ``∅``-graph reaches a strongly connected component
whose internal transitions carry every mark; a tuple does iff each of its configurations does.

Lower bound.  ``d_i(e)`` = least number of non-empty letters ``{a}``, ``a ∈ A_i`` (``∅`` free),
from ``e`` to an idle-accepting configuration of component ``i`` alone (0–1 BFS backwards on its
reachable graph; ``∞`` when none).  An action holds at most one atom, hence touches at most one
component, and every component must end idle-accepting, so

    h(e_1 … e_k, held) = Σ_i d_i(e_i)

never exceeds the actions still needed before idling (one action lowers it by at most one).  The
gripper alternates grasps and releases, so with ``G = Σ_i g_i`` grasp letters and ``R = Σ_i r_i``
release letters still needed (each counted alone, the other letters free) at least
``G' + max(R, G' − 1)`` actions remain from an empty gripper, ``G' = max(G, R)`` (symmetrically
when holding); the bound used is the larger of the two.  For pick-and-place each unfinished
``F(grasp(o) & F release(o, r))`` counts 2; for ``F grasp(m1) & … & F grasp(mn)`` it is ``2n − 1``.

Search.  Nodes are ``(tuple, held object)``; edges are the single actions the gripper allows
(grasp only when empty, release only the held object), minus banned ones.  A* with ``f = g + h``
(ties: deeper node first, then first generated; a node reached more cheaply later is expanded
again, so an admissible bound suffices) finds a shortest action sequence to an
idle-accepting node.  When none is reachable (recurrences such as ``GF``), the reachable product
is explored and degeneralised with the counter of :mod:`rip_opt.symbolic.buchi` (level ``0…K``,
level ``K`` accepting), and the prefix–cycle plan minimising ``|prefix| + |cycle|`` is chosen as
in the explicit controller.  Both searches stop with :class:`~rip_opt.errors.TaskError` past
``node_limit`` product nodes.
"""

from __future__ import annotations

import heapq
import itertools
import logging
from collections import deque
from collections.abc import Hashable, Iterable, Sequence
from typing import Any

from rip_opt.errors import TaskError
from rip_opt.symbolic.actions import Action, Node
from rip_opt.symbolic.alternating import build_vwaa
from rip_opt.symbolic.ast import TRUE, And, Formula, atoms_of, format_formula, to_nnf
from rip_opt.symbolic.sccs import strongly_connected_components

logger = logging.getLogger(__name__)

INF = float("inf")
COMPONENT_LIMIT = 20_000
"""Configurations a component may have before its lower bound ``d_i`` is dropped (taken as 0)."""
DEFAULT_NODE_LIMIT = 400_000
"""Product nodes a search may create before it gives up with a TaskError."""

Letter = frozenset[str]
State = tuple[int, ...]
PNode = tuple[State, "str | None"]


def split_conjuncts(formula: Formula) -> list[Formula]:
    """The top-level conjuncts of ``formula`` (an ``&``-tree flattened without recursion)."""
    out: list[Formula] = []
    stack = [formula]
    while stack:
        node = stack.pop()
        if isinstance(node, And):
            stack.append(node.right)
            stack.append(node.left)
        else:
            out.append(node)
    return out


def group_by_atoms(conjuncts: Sequence[Formula]) -> list[list[Formula]]:
    """Conjuncts grouped so that groups have pairwise disjoint atoms (union–find on shared atoms)."""
    parent = list(range(len(conjuncts)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[str, int] = {}
    for i, conjunct in enumerate(conjuncts):
        for atom in sorted(atoms_of(conjunct)):
            if atom in owner:
                parent[find(i)] = find(owner[atom])
            else:
                owner[atom] = i
    groups: dict[int, list[Formula]] = {}
    for i, conjunct in enumerate(conjuncts):
        groups.setdefault(find(i), []).append(conjunct)
    return list(groups.values())


def balanced_and(parts: Sequence[Formula]) -> Formula:
    """``parts[0] & … & parts[-1]`` as a balanced tree (logarithmic depth)."""
    if not parts:
        return TRUE
    if len(parts) == 1:
        return parts[0]
    middle = len(parts) // 2
    return And(balanced_and(parts[:middle]), balanced_and(parts[middle:]))


def _enabled(pos: int, neg: int, letter: int) -> bool:
    return not (pos & ~letter) and not (neg & letter)


def _covers(small: State, large: State) -> bool:
    """Whether every configuration of ``small`` is a subset of the one of ``large``."""
    return all(not (a & ~b) for a, b in zip(small, large, strict=True))


def _bits(mask: int) -> Iterable[int]:
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def _generalised_good(
    succ: Sequence[Sequence[tuple[int, int]]], full: int
) -> list[bool]:
    """Per node: whether it reaches an SCC whose internal edges carry every mark of ``full``."""
    plain = [[j for j, _ in row] for row in succ]
    component = strongly_connected_components(plain)
    covered: dict[int, int] = {}
    for i, edges in enumerate(succ):
        for j, marks in edges:
            if component[j] == component[i]:
                covered[component[i]] = covered.get(component[i], 0) | marks
    good_components = {c for c, marks in covered.items() if marks & full == full}
    good = [component[i] in good_components for i in range(len(succ))]
    pred: list[list[int]] = [[] for _ in succ]
    for i, targets in enumerate(plain):
        for j in targets:
            pred[j].append(i)
    queue = deque(i for i, g in enumerate(good) if g)
    while queue:
        j = queue.popleft()
        for i in pred[j]:
            if not good[i]:
                good[i] = True
                queue.append(i)
    return good


class LazyComponent:
    """The lazily built generalised Büchi automaton of one group of conjuncts (atoms ``atoms``)."""

    def __init__(self, formula: Formula) -> None:
        self.formula = formula
        self.text = format_formula(formula)
        self.vwaa = build_vwaa(to_nnf(formula))
        self.atoms: tuple[str, ...] = self.vwaa.atoms
        self.bit = {atom: 1 << i for i, atom in enumerate(self.atoms)}
        self.n_sets = len(self.vwaa.eventualities)
        self.full = (1 << self.n_sets) - 1
        self.initial: tuple[int, ...] = tuple(self.vwaa.initial)
        self._post: dict[tuple[int, int], tuple[tuple[int, int], ...]] = {}
        self._idle: dict[int, bool] = {}
        self._dist: dict[int, tuple[float, float, float]] = {}
        self.bound_dropped = False

    def mask(self, letter: Letter) -> int:
        """The letter restricted to this component's atoms, as a bit mask."""
        out = 0
        for atom in letter:
            out |= self.bit.get(atom, 0)
        return out

    def _marks(self, letter: int, target: int) -> int:
        delta = self.vwaa.delta
        marks = 0
        for j, state in enumerate(self.vwaa.eventualities):
            bit = 1 << state
            if not target & bit:
                marks |= 1 << j
                continue
            rest = target & ~bit
            if any(_enabled(p, n, letter) and not (e & ~rest) for p, n, e in delta[state]):
                marks |= 1 << j
        return marks

    def post(self, conf: int, letter: int) -> tuple[tuple[int, int], ...]:
        """Minimal ``(successor configuration, marks)`` pairs of ``conf`` on ``letter`` (memoised)."""
        key = (conf, letter)
        cached = self._post.get(key)
        if cached is not None:
            return cached
        partial = {0}
        for state in _bits(conf):
            options = {e for p, n, e in self.vwaa.delta[state] if _enabled(p, n, letter)}
            if not options:
                partial = set()
                break
            partial = {a | e for a in partial for e in options}
        labelled = sorted(
            ((e, self._marks(letter, e)) for e in partial), key=lambda t: (t[0].bit_count(), -t[1].bit_count(), t)
        )
        kept: list[tuple[int, int]] = []
        for e, marks in labelled:
            if not any(not (e2 & ~e) and not (marks & ~m2) for e2, m2 in kept):
                kept.append((e, marks))
        result = tuple(kept)
        self._post[key] = result
        return result

    def _explore(self, starts: Iterable[int], letters: Sequence[int], limit: int) -> tuple[
        list[int], list[list[tuple[int, int, int]]]
    ] | None:
        """Reachable configurations from ``starts`` on ``letters``: (nodes, rows of (target, marks, letter))."""
        index: dict[int, int] = {}
        nodes: list[int] = []
        for s in starts:
            if s not in index:
                index[s] = len(nodes)
                nodes.append(s)
        rows: list[list[tuple[int, int, int]]] = []
        done = 0
        while done < len(nodes):
            if len(nodes) > limit:
                return None
            conf = nodes[done]
            row = []
            for letter in letters:
                for target, marks in self.post(conf, letter):
                    if target not in index:
                        index[target] = len(nodes)
                        nodes.append(target)
                    row.append((index[target], marks, letter))
            rows.append(row)
            done += 1
        return nodes, rows

    def idle_accepting(self, conf: int) -> bool:
        """Whether ``conf`` accepts ``∅^ω`` (memoised for every configuration met on the way)."""
        known = self._idle.get(conf)
        if known is not None:
            return known
        explored = self._explore([conf], [0], COMPONENT_LIMIT)
        if explored is None:
            raise TaskError(
                f"the conjunct {self.text!r} has more than {COMPONENT_LIMIT} configurations on the empty "
                "letter alone; simplify it"
            )
        nodes, rows = explored
        good = _generalised_good([[(j, m) for j, m, _ in row] for row in rows], self.full)
        for c, g in zip(nodes, good, strict=True):
            self._idle[c] = g
        return self._idle[conf]

    def single_letters(self) -> list[int]:
        """The letters one action can make for this component: ``∅`` and each ``{a}``."""
        return [0] + [1 << i for i in range(len(self.atoms))]

    def distance(self, conf: int) -> tuple[float, float, float]:
        """``(d_i, g_i, r_i)`` at ``conf``: least non-empty single letters, least grasp letters and least
        release letters to an idle-accepting configuration (each a lower bound; 0 when dropped)."""
        if self.bound_dropped:
            return (0.0, 0.0, 0.0)
        known = self._dist.get(conf)
        if known is not None:
            return known
        explored = self._explore([conf, *self._dist], self.single_letters(), COMPONENT_LIMIT)
        if explored is None:
            logger.info("lower bound dropped for the conjunct %s (over %d configurations)", self.text, COMPONENT_LIMIT)
            self.bound_dropped = True
            return (0.0, 0.0, 0.0)
        nodes, rows = explored
        grasps = sum(1 << i for i, atom in enumerate(self.atoms) if atom.startswith("grasp("))
        weights = (lambda x: 0 if x == 0 else 1, lambda x: 1 if x & grasps else 0,
                   lambda x: 1 if x and not x & grasps else 0)
        tables = []
        for weight in weights:
            pred: list[list[tuple[int, int]]] = [[] for _ in nodes]
            for i, row in enumerate(rows):
                for j, _, letter in row:
                    pred[j].append((i, weight(letter)))
            dist = [INF] * len(nodes)
            queue: deque[int] = deque()
            for i, c in enumerate(nodes):
                if self.idle_accepting(c):
                    dist[i] = 0.0
                    queue.append(i)
            while queue:  # 0-1 BFS backwards
                j = queue.popleft()
                for i, w in pred[j]:
                    if dist[j] + w < dist[i]:
                        dist[i] = dist[j] + w
                        if w == 0:
                            queue.appendleft(i)
                        else:
                            queue.append(i)
            tables.append(dist)
        for k, c in enumerate(nodes):
            self._dist[c] = (tables[0][k], tables[1][k], tables[2][k])
        return self._dist[conf]

    def accepts(self, prefix: Sequence[Letter], cycle: Sequence[Letter]) -> bool:
        """Whether this component accepts ``prefix · cycle^ω`` (product with the lasso positions)."""
        letters = [self.mask(x) for x in (*prefix, *cycle)]
        length = len(letters)
        index: dict[tuple[int, int], int] = {}
        nodes: list[tuple[int, int]] = []
        for conf in self.initial:
            if (conf, 0) not in index:
                index[(conf, 0)] = len(nodes)
                nodes.append((conf, 0))
        starts = len(nodes)
        rows: list[list[tuple[int, int]]] = []
        done = 0
        while done < len(nodes):
            conf, i = nodes[done]
            nxt = i + 1 if i + 1 < length else len(prefix)
            row = []
            for target, marks in self.post(conf, letters[i]):
                key = (target, nxt)
                if key not in index:
                    index[key] = len(nodes)
                    nodes.append(key)
                row.append((index[key], marks))
            rows.append(row)
            done += 1
        good = _generalised_good(rows, self.full)
        return any(good[i] for i in range(starts))

    def nonempty(self, letters: Sequence[int]) -> bool | None:
        """Whether some word over ``letters`` is accepted (None when too large to decide here)."""
        explored = self._explore(self.initial, letters, COMPONENT_LIMIT)
        if explored is None:
            return None
        nodes, rows = explored
        good = _generalised_good([[(j, m) for j, m, _ in row] for row in rows], self.full)
        return any(good[i] for i in range(len(self.initial)) if i < len(nodes)) and bool(self.initial)


class LazyProduct:
    """The product of the components' lazy automata with the gripper, and its two searches.

    ``actions`` are the controller's :class:`~rip_opt.symbolic.actions.Action` values; ``banned`` is
    the controller's set of ``(state, held, action)`` triples (read live).
    """

    def __init__(self, formula: Formula, actions: Sequence[Action], banned: set[tuple[Hashable, str | None, Action]],
                 node_limit: int = DEFAULT_NODE_LIMIT) -> None:
        groups = group_by_atoms(split_conjuncts(formula))
        self.components = [LazyComponent(balanced_and(group)) for group in groups]
        self.offsets: list[int] = []
        total = 0
        for component in self.components:
            self.offsets.append(total)
            total += component.n_sets
        self.n_sets = total
        self.full = (1 << total) - 1
        self.actions = tuple(actions)
        self.banned = banned
        self.node_limit = node_limit
        self.pruned_edges: list[tuple[int, int]] = []
        self.initial: frozenset[State] = frozenset(itertools.product(*(c.initial for c in self.components)))
        self._moves: dict[str | None, list[Action]] = {None: [a for a in self.actions if a.kind == "grasp"]}
        for a in self.actions:
            if a.kind == "release":
                self._moves.setdefault(a.obj, []).append(a)
        self._still: dict[State, tuple[tuple[int, ...], int]] = {}
        self._owner = {atom: i for i, c in enumerate(self.components) for atom in c.atoms}
        self._h: dict[State, tuple[float, float, float]] = {}
        logger.debug("lazy product of %d component(s), %d acceptance sets", len(self.components), total)

    # ------------------------------------------------------------- automaton
    def _moving(self, state: State) -> tuple[tuple[int, ...], int]:
        """Components whose configuration changes (or branches) on ``∅``, and the marks of the others."""
        cached = self._still.get(state)
        if cached is None:
            moving = []
            marks = 0
            for i, (component, conf) in enumerate(zip(self.components, state, strict=True)):
                opts = component.post(conf, 0)
                if len(opts) == 1 and opts[0][0] == conf:
                    marks |= opts[0][1] << self.offsets[i]
                else:
                    moving.append(i)
            cached = (tuple(moving), marks)
            self._still[state] = cached
        return cached

    def successors(self, state: State, letter: Letter) -> list[tuple[State, int]]:
        """``(successor tuple, marks)`` pairs of ``state`` on ``letter``.

        Only the components that read an atom of the letter, or that move on ``∅``, are visited;
        the others keep their configuration (and their ``∅`` marks).  The lower bound of each
        successor is derived from the one of ``state`` and kept.
        """
        moving, marks = self._moving(state)
        touched = sorted({*moving, *(self._owner[a] for a in letter if a in self._owner)})
        options = []
        for i in touched:
            component = self.components[i]
            opts = component.post(state[i], component.mask(letter))
            if not opts:
                return []
            options.append(opts)
        if len(touched) != len(moving):  # some touched component was still: its ∅ marks do not apply
            for i in touched:
                if i not in moving:
                    marks &= ~(self.components[i].full << self.offsets[i])
        h = self._h.get(state)
        out = []
        for combo in itertools.product(*options):
            after = list(state)
            m = marks
            for i, (conf, cm) in zip(touched, combo, strict=True):
                after[i] = conf
                m |= cm << self.offsets[i]
            target = tuple(after)
            if h is not None and target not in self._h:
                new = list(h)
                for i in touched:
                    before, after_i = self.components[i].distance(state[i]), self.components[i].distance(target[i])
                    for k in range(3):
                        new[k] += after_i[k] - before[k]
                self._h[target] = (new[0], new[1], new[2])
            out.append((target, m))
        return out

    def post(self, states: frozenset[State], letter: Letter) -> frozenset[State]:
        """The minimal tuples of ``{s' | s ∈ states, s →letter s'}``.

        A tuple whose every configuration contains the other's is dropped: a configuration is a
        conjunction of VWAA states, so a smaller one accepts a superset of words.
        """
        found = {t for s in states for t, _ in self.successors(s, letter)}
        return frozenset(t for t in found if not any(u != t and _covers(u, t) for u in found))

    def idle_accepting(self, state: State) -> bool:
        """Whether every configuration of the tuple accepts ``∅^ω``."""
        return all(c.idle_accepting(conf) for c, conf in zip(self.components, state, strict=True))

    def bound(self, node: PNode) -> float:
        """The admissible lower bound on the actions before idling from ``node = (tuple, held)``.

        ``max(D, alternation)`` with ``D = Σ_i d_i``, ``G = Σ_i g_i``, ``R = Σ_i r_i`` (grasp and
        release letters the components still need) and, since the gripper alternates grasps and
        releases, at least ``G' = max(G, R)`` grasps then ``max(R, G' - 1)`` releases from an empty
        gripper, or ``R' = max(G, R)`` releases and ``max(G, R' - 1)`` grasps when holding.
        """
        state, held = node
        sums = self._h.get(state)
        if sums is None:
            totals = [0.0, 0.0, 0.0]
            for c, conf in zip(self.components, state, strict=True):
                for k, v in enumerate(c.distance(conf)):
                    totals[k] += v
            sums = (totals[0], totals[1], totals[2])
            self._h[state] = sums
        total, grasps, releases = sums
        if total == INF or grasps == INF or releases == INF:
            return INF
        first = max(grasps, releases)
        alternation = first + (max(releases, first - 1) if held is None else max(grasps, first - 1))
        return max(total, alternation if first > 0 else 0.0)

    def accepts(self, prefix: Sequence[Letter], cycle: Sequence[Letter]) -> bool:
        """Whether the lasso ``prefix · cycle^ω`` is accepted: by every component (disjoint atoms)."""
        if not cycle:
            raise TaskError("the cycle of a lasso word must hold at least one letter")
        return all(c.accepts(prefix, cycle) for c in self.components)

    # ------------------------------------------------------------- searches
    def _edges(self, node: PNode) -> list[tuple[Action, PNode, int]]:
        state, held = node
        out = []
        for action in self._moves.get(held, ()):
            if (state, held, action) in self.banned:
                continue
            after = action.obj if action.kind == "grasp" else None
            for target, marks in self.successors(state, action.letter):
                out.append((action, (target, after), marks))
        return out

    def _too_large(self, what: str) -> TaskError:
        return TaskError(
            f"the task's product with the gripper exceeds {self.node_limit} nodes in the {what}; "
            "split the task into smaller ones or give fewer objects"
        )

    def search_idle(self, starts: Sequence[PNode]) -> tuple[list[tuple[PNode, Action]], PNode] | None:
        """A*: a shortest action sequence from one of ``starts`` to an idle-accepting node, or None."""
        counter = itertools.count()
        heap: list[tuple[float, int, int, PNode]] = []
        best: dict[PNode, int] = {}
        parent: dict[PNode, tuple[PNode, Action] | None] = {}
        for node in starts:
            h = self.bound(node)
            if h < INF and node not in best:
                best[node] = 0
                parent[node] = None
                heapq.heappush(heap, (h, 0, next(counter), node))
        closed: set[PNode] = set()
        while heap:
            _, neg_g, _, node = heapq.heappop(heap)
            if -neg_g != best[node]:
                continue  # stale entry: the node was reached more cheaply since
            closed.add(node)
            if self.idle_accepting(node[0]):
                steps: list[tuple[PNode, Action]] = []
                current = node
                while (link := parent[current]) is not None:
                    steps.append(link)
                    current = link[0]
                return steps[::-1], node
            if len(closed) > self.node_limit:
                raise self._too_large("search for a plan that ends by idling")
            g = best[node] + 1
            for action, nxt, _ in self._edges(node):
                if best.get(nxt, g + 1) <= g:
                    continue
                h = self.bound(nxt)
                if h == INF:
                    continue
                best[nxt] = g
                parent[nxt] = (node, action)
                heapq.heappush(heap, (g + h, -g, next(counter), nxt))
        return None

    def search_lasso(self, starts: Sequence[PNode]) -> tuple[list[tuple[PNode, Action]], int, PNode] | None:
        """Least ``|prefix| + |cycle|`` plan (idling costs 0) on the explored, degeneralised product."""
        index: dict[PNode, int] = {}
        nodes: list[PNode] = []
        for node in starts:
            if node not in index:
                index[node] = len(nodes)
                nodes.append(node)
        rows: list[list[tuple[Action, int, int]]] = []
        done = 0
        while done < len(nodes):
            if len(nodes) > self.node_limit:
                raise self._too_large("search for a prefix and a cycle")
            row = []
            for action, nxt, marks in self._edges(nodes[done]):
                if nxt not in index:
                    index[nxt] = len(nodes)
                    nodes.append(nxt)
                row.append((action, index[nxt], marks))
            rows.append(row)
            done += 1
        k = self.n_sets

        def level_after(marks: int, level: int) -> int:
            j = 0 if level == k else level
            while j < k and (marks >> j) & 1:
                j += 1
            return j

        levels = k + 1
        n = len(nodes) * levels

        def dsucc(d: int) -> list[tuple[Action, int]]:
            i, level = divmod(d, levels)
            return [(a, j * levels + level_after(m, level)) for a, j, m in rows[i]]

        def shortest_cycle(start: int) -> list[tuple[int, Action]] | None:
            parent: dict[int, tuple[int, Action]] = {}
            queue = deque([start])
            while queue:
                d = queue.popleft()
                for a, e in dsucc(d):
                    if e == start:
                        steps = [(d, a)]
                        while d != start:
                            d, act = parent[d]
                            steps.append((d, act))
                        return steps[::-1]
                    if e not in parent and e != start:
                        parent[e] = (d, a)
                        queue.append(e)
            return None

        goal_cost: dict[int, int] = {}
        cycles: dict[int, list[tuple[int, Action]]] = {}
        for i, node in enumerate(nodes):
            if self.idle_accepting(node[0]):
                for level in range(levels):
                    goal_cost[i * levels + level] = 0
        for i in range(len(nodes)):
            d = i * levels + k
            if d in goal_cost:
                continue
            cycle = shortest_cycle(d)
            if cycle is not None:
                goal_cost[d] = len(cycle)
                cycles[d] = cycle
        preds: list[list[int]] = [[] for _ in range(n)]
        for d in range(n):
            for _, e in dsucc(d):
                preds[e].append(d)
        cost: dict[int, int] = {}
        heap = [(c, d) for d, c in goal_cost.items()]
        heapq.heapify(heap)
        while heap:
            c, d = heapq.heappop(heap)
            if d in cost:
                continue
            cost[d] = c
            for p in preds[d]:
                if p not in cost:
                    heapq.heappush(heap, (c + 1, p))
        start_options = [index[node] * levels for node in starts if index[node] * levels in cost]
        if not start_options:
            return None
        d = min(start_options, key=lambda s: (cost[s], s))
        prefix: list[tuple[PNode, Action]] = []
        while goal_cost.get(d) != cost[d]:
            action, e = next((a, e) for a, e in dsucc(d) if cost.get(e) == cost[d] - 1)
            prefix.append((nodes[d // levels], action))
            d = e
        goal = nodes[d // levels]
        cycle_steps = [] if goal_cost[d] == 0 else [(nodes[x // levels], a) for x, a in cycles[d]]
        return prefix + cycle_steps, len(prefix), goal

    # ------------------------------------------------------------- explanations
    def why_unsatisfiable(self) -> str:
        """Why no plan exists from the start (no failures yet): the first component that explains it."""
        for component in self.components:
            letters = list(range(1 << len(component.atoms))) if len(component.atoms) <= 10 else None
            if not component.initial or (letters is not None and component.nonempty(letters) is False):
                return (
                    f"the formula is unsatisfiable (the conjunct {component.text!r} accepts no word)"
                )
        for component in self.components:
            if component.nonempty(component.single_letters()) is False:
                return (
                    f"by one action at a time: the conjunct {component.text!r} requires several actions at once"
                )
        return (
            "no sequence of single actions the gripper allows (grasp only when empty, release only the "
            "held object) is accepted"
        )


class LazyEngine:
    """:class:`LazyProduct` behind the controller's :class:`~rip_opt.symbolic.engine.ProductEngine` interface."""

    def __init__(self, formula: Formula, actions: tuple[Action, ...],
                 banned: set[tuple[Any, str | None, Action]], node_limit: int) -> None:
        self.product = LazyProduct(formula, actions, banned, node_limit)
        self.initial: frozenset[Any] = self.product.initial
        self.pruned_edges: list[tuple[int, int]] = []

    def refresh(self) -> None:
        """Nothing to recompute: bans are read during every search."""

    def _plan_from(self, starts: list[Node]) -> tuple[list[tuple[Node, Action]], int, Node] | None:
        found = self.product.search_idle(starts)
        if found is not None:
            steps, goal = found
            return steps, len(steps), goal
        return self.product.search_lasso(starts)

    def plan(self, starts: list[Node], aim: Any = None) -> tuple[list[tuple[Node, Action]], int, Node] | None:
        """Plan that ends by idling (A*) if any, else the cheapest prefix–cycle plan; first into ``aim``."""
        if aim is not None:
            best: tuple[int, Action, tuple[list[tuple[Node, Action]], int, Node]] | None = None
            for node in starts:
                for action, nxt, _ in self.product._edges(node):
                    if nxt[0] != aim:
                        continue
                    found = self._plan_from([nxt])
                    if found is not None and (best is None or (len(found[0]), action) < best[:2]):
                        steps, length, goal = found
                        best = (len(steps), action, ([(node, action), *steps], length + 1, goal))
            if best is not None:
                return best[2]
        return self._plan_from(starts)

    def post(self, states: frozenset[Any], letter: frozenset[str]) -> frozenset[Any]:
        return self.product.post(states, letter)

    def viable(self, states: frozenset[Any], holding: str | None) -> bool:
        return bool(states) and self._plan_from([(s, holding) for s in sorted(states)]) is not None

    def accepts(self, prefix: Sequence[frozenset[str]], cycle: Sequence[frozenset[str]]) -> bool:
        return self.product.accepts(prefix, cycle)

    def why_unsatisfiable(self) -> str:
        reason = self.product.why_unsatisfiable()
        return (" " if reason.startswith("by ") else ": ") + reason
