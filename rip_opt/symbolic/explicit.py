"""The explicit product: the whole Büchi automaton times the gripper, with the cost-to-go of every node.

Used by :class:`~rip_opt.symbolic.controller.SymbolicController` for small tasks (``method =
"explicit"``); it implements :class:`~rip_opt.symbolic.engine.ProductEngine`, as the lazy engine does.
"""

from __future__ import annotations

import heapq
import logging
from collections import deque
from collections.abc import Sequence
from typing import Any

from rip_opt.symbolic.actions import Action, Node, _gripper_step
from rip_opt.symbolic.buchi import BuchiAutomaton
from rip_opt.symbolic.sccs import nontrivial_components, strongly_connected_components

logger = logging.getLogger(__name__)

class ExplicitProduct:
    """The whole Büchi automaton's product with the gripper, with cost-to-go of every node.

    ``banned`` is the controller's set of ``(state, held, action)`` triples; :meth:`refresh`
    recomputes the costs after it changed.
    """

    def __init__(self, automaton: BuchiAutomaton, actions: tuple[Action, ...], objects: tuple[str, ...],
                 banned: set[tuple[Any, str | None, Action]]) -> None:
        self.automaton = automaton
        self.actions = actions
        self.objects = objects
        self.banned = banned
        self.initial: frozenset[Any] = frozenset({automaton.initial})
        self._moves, self.pruned_edges = self._feasible_moves()
        self._idle_states = self._idle_accepting_states()
        self._cost: dict[Node, int] = {}
        self._goal_cost: dict[Node, int] = {}
        self.refresh()

    def _feasible_moves(self) -> tuple[dict[int, list[tuple[Action, int]]], list[tuple[int, int]]]:
        """Per state, the (action, next state) pairs of feasible edges; and the pruned edges."""
        graph = self.automaton.graph
        moves: dict[int, list[tuple[Action, int]]] = {q: [] for q in graph.nodes}
        pruned = []
        for source, target, data in graph.edges(data=True):
            guard = data["guard"]
            usable = [a for a in self.actions if guard.satisfied_by(a.letter)]
            if not usable:
                pruned.append((source, target))
            moves[source].extend((a, target) for a in usable)
        for q in moves:
            moves[q].sort()
        return moves, pruned

    def _idle_accepting_states(self) -> frozenset[int]:
        """States from which the idle word ``∅^ω`` is accepted."""
        graph = self.automaton.graph
        nodes = sorted(graph.nodes)
        index = {q: i for i, q in enumerate(nodes)}
        empty: frozenset[str] = frozenset()
        succ = [
            [index[t] for t in graph.successors(q) if graph.edges[q, t]["guard"].satisfied_by(empty)]
            for q in nodes
        ]
        component = strongly_connected_components(succ)
        cyclic = nontrivial_components(succ, component)
        good = {i for i, q in enumerate(nodes) if q in self.automaton.accepting and component[i] in cyclic}
        # close backwards under ∅-edges: states that reach an accepting ∅-cycle
        reach = set(good)
        changed = True
        while changed:
            changed = False
            for i in range(len(nodes)):
                if i not in reach and any(j in reach for j in succ[i]):
                    reach.add(i)
                    changed = True
        return frozenset(nodes[i] for i in reach)

    def _edges(self, node: Node) -> list[tuple[Action, Node]]:
        q, holding = node
        out = []
        for action, target in self._moves[q]:
            allowed, held = _gripper_step(holding, action)
            if allowed and (q, holding, action) not in self.banned:
                out.append((action, (target, held)))
        return out

    def _all_nodes(self) -> list[Node]:
        holds: list[str | None] = [None, *self.objects]
        return [(q, h) for q in sorted(self.automaton.graph.nodes) for h in holds]

    def _shortest_cycle(self, start: Node) -> list[tuple[Node, Action]] | None:
        """Shortest nonempty product cycle through ``start`` as (node, action) steps, or None."""
        parent: dict[Node, tuple[Node, Action]] = {}
        queue: deque[Node] = deque()
        for action, nxt in self._edges(start):
            if nxt == start:
                return [(start, action)]
            if nxt not in parent:
                parent[nxt] = (start, action)
                queue.append(nxt)
        while queue:
            node = queue.popleft()
            for action, nxt in self._edges(node):
                if nxt == start:
                    steps = [(node, action)]
                    while node != start:
                        prev, act = parent[node]
                        steps.append((prev, act))
                        node = prev
                    return steps[::-1]
                if nxt not in parent and nxt != start:
                    parent[nxt] = (node, action)
                    queue.append(nxt)
        return None

    def refresh(self) -> None:
        """Goal costs and cost-to-go of every product node (Dijkstra backwards from the goals)."""
        nodes = self._all_nodes()
        preds: dict[Node, list[Node]] = {n: [] for n in nodes}
        for node in nodes:
            for _, nxt in self._edges(node):
                preds[nxt].append(node)
        goal_cost: dict[Node, int] = {}
        for node in nodes:
            q = node[0]
            if q in self._idle_states:
                goal_cost[node] = 0
            elif q in self.automaton.accepting:
                cycle = self._shortest_cycle(node)
                if cycle is not None:
                    goal_cost[node] = len(cycle)
        order = {node: i for i, node in enumerate(nodes)}  # nodes hold None, so heap on their index
        cost: dict[Node, int] = {}
        heap = [(c, order[n]) for n, c in goal_cost.items()]
        heapq.heapify(heap)
        while heap:
            c, i = heapq.heappop(heap)
            node = nodes[i]
            if node in cost:
                continue
            cost[node] = c
            for prev in preds[node]:
                if prev not in cost:
                    heapq.heappush(heap, (c + 1, order[prev]))
        self._goal_cost, self._cost = goal_cost, cost

    def _path_from(self, node: Node) -> tuple[list[tuple[Node, Action]], Node]:
        """Optimal prefix steps from ``node`` to the goal it leads to (cost must be finite)."""
        steps: list[tuple[Node, Action]] = []
        while self._goal_cost.get(node) != self._cost[node]:
            target = self._cost[node] - 1
            action, nxt = next((a, n) for a, n in self._edges(node) if self._cost.get(n) == target)
            steps.append((node, action))
            node = nxt
        return steps, node

    def plan(self, starts: list[Node], aim: Any = None) -> tuple[list[tuple[Node, Action]], int, Node] | None:
        """(prefix + cycle steps, prefix length, goal) of the cheapest plan; first into ``aim`` if possible."""
        first: tuple[Node, Action, Node] | None = None
        if aim is not None:
            options = [
                (node, action, nxt)
                for node in starts
                for action, nxt in self._edges(node)
                if nxt[0] == aim and nxt in self._cost
            ]
            if options:
                first = min(options, key=lambda o: (self._cost[o[2]], o[1], o[0][0]))
        if first is not None:
            rest, goal = self._path_from(first[2])
            prefix = [(first[0], first[1]), *rest]
        else:
            reachable = [n for n in starts if n in self._cost]
            if not reachable:
                return None
            start = min(reachable, key=lambda n: (self._cost[n], n[0]))
            prefix, goal = self._path_from(start)
        cycle = [] if goal[0] in self._idle_states else (self._shortest_cycle(goal) or [])
        return prefix + cycle, len(prefix), goal

    def post(self, states: frozenset[Any], letter: frozenset[str]) -> frozenset[Any]:
        """``{q' | q ∈ states, q →letter q'}``."""
        return frozenset(t for q in states for t in self.automaton.successors(q, letter))

    def viable(self, states: frozenset[Any], holding: str | None) -> bool:
        """Whether some product node ``(q, holding)``, ``q ∈ states``, still reaches a goal."""
        return any((q, holding) in self._cost for q in states)

    def accepts(self, prefix: Sequence[frozenset[str]], cycle: Sequence[frozenset[str]]) -> bool:
        """Whether the lasso ``prefix · cycle^ω`` is accepted."""
        return self.automaton.accepts(prefix, cycle)

    def _language_empty(self) -> bool:
        """Whether no accepting state lies on a cycle (every state is reachable after simplification)."""
        graph = self.automaton.graph
        nodes = sorted(graph.nodes)
        index = {q: i for i, q in enumerate(nodes)}
        succ = [[index[t] for t in graph.successors(q)] for q in nodes]
        component = strongly_connected_components(succ)
        cyclic = nontrivial_components(succ, component)
        return not any(q in self.automaton.accepting and component[index[q]] in cyclic for q in nodes)

    def why_unsatisfiable(self) -> str:
        """Why no plan exists from the start (appended to "task … cannot be satisfied")."""
        if self._language_empty():
            return ": the formula is unsatisfiable (its Büchi automaton accepts no word)"
        if self.pruned_edges:
            guards = sorted({str(self.automaton.guard(s, t)) for s, t in self.pruned_edges})
            return (
                " by one action at a time: the automaton edges it needs require several "
                f"actions at once (pruned guards: {', '.join(guards)})"
            )
        return (
            ": no sequence of single actions the gripper allows (grasp only when empty, release "
            "only the held object) is accepted"
        )
