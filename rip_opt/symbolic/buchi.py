"""Büchi automaton: degeneralisation of the TGBA, simplification, and the public automaton type.

Degeneralisation (LTL2BA's counter): with acceptance sets ``T_0 … T_{k-1}`` a Büchi state is a pair
``(g, i)`` of a TGBA state and a level ``0 ≤ i ≤ k``; level ``k`` is accepting.  Taking a TGBA
transition with acceptance sets ``A`` from level ``i`` goes to level ``next(A, i')`` with
``i' = 0`` if ``i = k`` else ``i``, where ``next(A, j) = next(A, j + 1)`` while ``j < k`` and
``T_j ∈ A``, else ``j`` — so one step may pass several sets.  An extra initial state has the
transitions of every initial TGBA state from level 0.  ``k = 0`` makes every state accepting.
The sets may be taken in any order; :func:`smallest_buchi` tries the given order and its reverse
(LTL2BA's, innermost eventuality first) on small automata and keeps the smaller result.

Simplification (all language-preserving): a transition is dropped when another to the same target
has a weaker cube; states that cannot reach an accepting cycle are removed; states with the same
acceptance and the same transitions modulo the merge are merged (coarsest stable partition).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from operator import itemgetter
from typing import TYPE_CHECKING

from rip_opt.symbolic.generalized import TGBA
from rip_opt.symbolic.guards import Guard, GuardFactory, MaskCube, minimal_mask_cubes
from rip_opt.symbolic.sccs import nontrivial_components, strongly_connected_components

if TYPE_CHECKING:  # networkx is imported where a graph is built (import time of the package)
    import networkx as nx

BTransition = tuple[int, int, int]
"""``(pos, neg, target)`` with cube masks over the atom list."""

Letter = frozenset[str]
_target = itemgetter(2)


def _prune_same_target(ts: Iterable[BTransition]) -> list[BTransition]:
    """Drop ``(p, n, q)`` when another ``(p', n', q)`` has ``p' ⊆ p`` and ``n' ⊆ n``.

    Transitions are grouped by target first, so the domination test only compares cubes that share
    a target: linear in the number of transitions when targets are distinct (the usual case).
    """
    ts = list(ts)
    if len({t[2] for t in ts}) == len(ts):  # no two transitions share a target: nothing to drop
        return ts
    by_target: dict[int, list[MaskCube]] = {}
    for pos, neg, q in ts:
        group = by_target.get(q)
        if group is None:
            by_target[q] = [(pos, neg)]
        elif (pos, neg) not in group:
            group.append((pos, neg))
    out: list[BTransition] = []
    for q in sorted(by_target):
        group = by_target[q]
        if len(group) == 1:
            pos, neg = group[0]
            out.append((pos, neg, q))
        else:
            out.extend((pos, neg, q) for pos, neg in minimal_mask_cubes(group))
    return out


def degeneralise(
    tgba: TGBA, order: Sequence[int] | None = None
) -> tuple[list[list[BTransition]], list[bool]]:
    """Counter degeneralisation; state 0 is the initial state.  Returns (transitions, accepting).

    ``order`` lists the acceptance sets in the order the counter waits for them (default
    ``0 … k-1``); every order gives the same language, but not the same number of states.
    """
    k = tgba.n_sets
    sets = list(range(k)) if order is None else list(order)
    if sorted(sets) != list(range(k)):
        raise ValueError(f"order must be a permutation of 0..{k - 1}, got {sets}")
    identity = sets == list(range(k))
    reordered: dict[int, int] = {}

    def in_order(acc: int) -> int:
        if identity:
            return acc
        value = reordered.get(acc)
        if value is None:
            value = sum(1 << position for position, j in enumerate(sets) if (acc >> j) & 1)
            reordered[acc] = value
        return value

    def level_after(acc: int, level: int) -> int:
        j = 0 if level == k else level
        acc = in_order(acc)
        while j < k and (acc >> j) & 1:
            j += 1
        return j

    index: dict[tuple[int, int], int] = {(-1, 0): 0}
    keys: list[tuple[int, int]] = [(-1, 0)]
    trans: list[list[BTransition]] = []
    done = 0
    while done < len(keys):
        g, level = keys[done]
        sources = tgba.initial if g == -1 else (g,)
        row = []
        for source in sources:
            for pos, neg, to, acc in tgba.transitions[source]:
                key = (to, level_after(acc, level))
                if key not in index:
                    index[key] = len(keys)
                    keys.append(key)
                row.append((pos, neg, index[key]))
        trans.append(_prune_same_target(row))
        done += 1
    accepting = [level == k for _, level in keys]
    accepting[0] = k == 0
    return trans, accepting


def _restrict(
    trans: list[list[BTransition]], accepting: list[bool], keep: Sequence[int]
) -> tuple[list[list[BTransition]], list[bool]]:
    """The sub-automaton on ``keep`` (``keep[0]`` becomes state 0), transitions outside dropped."""
    renumber = {old: new for new, old in enumerate(keep)}
    new_trans = [[(p, n, renumber[q]) for p, n, q in trans[old] if q in renumber] for old in keep]
    return new_trans, [accepting[old] for old in keep]


def _useful_states(trans: list[list[BTransition]], accepting: list[bool]) -> list[int]:
    """State 0 and every state reachable from it that can reach an accepting state on a cycle."""
    succ = [[q for _, _, q in ts] for ts in trans]
    component = strongly_connected_components(succ)
    cyclic = nontrivial_components(succ, component)
    good = {s for s in range(len(trans)) if accepting[s] and component[s] in cyclic}
    pred: list[list[int]] = [[] for _ in trans]
    for s, targets in enumerate(succ):
        for q in targets:
            pred[q].append(s)
    co_reach = set(good)
    queue = deque(good)
    while queue:
        s = queue.popleft()
        for r in pred[s]:
            if r not in co_reach:
                co_reach.add(r)
                queue.append(r)
    order = [0]
    seen = {0}
    queue = deque([0])
    while queue:
        s = queue.popleft()
        for q in succ[s]:
            if q in co_reach and q not in seen:
                seen.add(q)
                order.append(q)
                queue.append(q)
    return order


def _merge_bisimilar(
    trans: list[list[BTransition]], accepting: list[bool]
) -> tuple[list[list[BTransition]], list[bool], bool]:
    """Quotient by the coarsest partition respecting acceptance and transitions (state 0 stays 0).

    The signature of a state is its set of transitions with targets replaced by their blocks (and
    dominated ones dropped); blocks are split until every member of a block has the same
    signature.  After the first round only the predecessors of states that changed block are
    re-examined (the others' signatures cannot have changed).
    """
    n = len(trans)
    block = [1 if accepting[s] else 0 for s in range(n)]
    members: dict[int, list[int]] = {}
    for s in range(n):
        members.setdefault(block[s], []).append(s)
    pred: list[list[int]] = [[] for _ in range(n)]
    for s, ts in enumerate(trans):
        for _, _, q in ts:
            pred[q].append(s)
    # a transition (p, n, block) is packed into one int (p | n << k | block << 2k) to keep the
    # signatures cheap to build and compare
    shift = max((max(p, ng).bit_length() for ts in trans for p, ng, _ in ts), default=0)
    signature: list[frozenset[int]] = [frozenset()] * n
    dirty = set(range(n))
    next_id = 2
    while dirty:
        for s in dirty:
            row = trans[s]
            targets = {block[q] for _, _, q in row}
            if len(targets) == len(row):
                signature[s] = frozenset(p | ng << shift | block[q] << 2 * shift for p, ng, q in row)
                continue
            # two targets fell into one block: keep the weakest cubes into each block
            by_block: dict[int, set[MaskCube]] = {}
            for p, ng, q in row:
                by_block.setdefault(block[q], set()).add((p, ng))
            codes: list[int] = []
            for b, cubes in by_block.items():
                weakest = cubes if len(cubes) == 1 else minimal_mask_cubes(cubes)
                codes.extend(p | ng << shift | b << 2 * shift for p, ng in weakest)
            signature[s] = frozenset(codes)
        moved: list[int] = []
        for b in sorted({block[s] for s in dirty}):
            groups: dict[frozenset[int], list[int]] = {}
            for s in members[b]:
                groups.setdefault(signature[s], []).append(s)
            if len(groups) == 1:
                continue
            parts = sorted(groups.values(), key=lambda part: (-len(part), part[0]))
            members[b] = parts[0]
            for part in parts[1:]:
                members[next_id] = part
                for s in part:
                    block[s] = next_id
                moved.extend(part)
                next_id += 1
        dirty = {r for s in moved for r in pred[s]}
    # renumber blocks with the initial state's block first, in BFS order of representatives
    representative: dict[int, int] = {}
    for s in range(n):
        representative.setdefault(block[s], s)
    n_blocks = len(representative)
    if n_blocks == n:
        return trans, accepting, False
    order = sorted(representative, key=lambda b: (b != block[0], representative[b]))
    renumber = {b: i for i, b in enumerate(order)}
    merged: list[list[BTransition]] = []
    merged_acc: list[bool] = []
    for b in order:
        rep = representative[b]
        merged.append(_prune_same_target((p, ng, renumber[block[q]]) for p, ng, q in trans[rep]))
        merged_acc.append(accepting[rep])
    return merged, merged_acc, True


def _merge_acyclic_twins(
    trans: list[list[BTransition]], accepting: list[bool]
) -> tuple[list[list[BTransition]], list[bool], bool]:
    """Merge every state on no cycle into another state with exactly the same transitions.

    A run visits a state ``s`` on no cycle at most once, so its acceptance never matters; if ``t``
    has the transitions of ``s``, redirecting the edges into ``s`` to ``t`` keeps the language.
    All such merges are done at once: a run meets the finitely many acyclic states finitely often
    in total, so retargeting all of them changes no run's acceptance.  A state that transitions
    into ``s`` cannot have the moves of ``s`` (``s`` would be on a self-loop), so no merged
    state is the twin of another.
    """
    succ = [[q for _, _, q in ts] for ts in trans]
    component = strongly_connected_components(succ)
    cyclic = nontrivial_components(succ, component)
    moves = [frozenset(ts) for ts in trans]
    owner: dict[frozenset[BTransition], int] = {}
    for s in range(len(trans)):
        if component[s] in cyclic:
            owner.setdefault(moves[s], s)
    into: dict[int, int] = {}
    for s in range(len(trans)):
        if component[s] not in cyclic:
            twin = owner.setdefault(moves[s], s)
            if twin != s:
                into[s] = twin
    if not into:
        return trans, accepting, False
    new_trans, new_accepting = _redirect_all(trans, accepting, into)
    return new_trans, new_accepting, True


def _redirect_all(
    trans: list[list[BTransition]], accepting: list[bool], into: dict[int, int]
) -> tuple[list[list[BTransition]], list[bool]]:
    """Remove the states ``gone`` in ``into``, sending their incoming edges to ``into[gone]``.

    The target of the initial state becomes the initial state when the initial state goes.
    """
    keep = [s for s in range(len(trans)) if s not in into]
    if 0 in into:
        keep.remove(into[0])
        keep.insert(0, into[0])
    renumber = {old: new for new, old in enumerate(keep)}
    for gone, target in into.items():
        renumber[gone] = renumber[target]
    new_trans = [_prune_same_target((p, n, renumber[q]) for p, n, q in trans[old]) for old in keep]
    return new_trans, [accepting[old] for old in keep]


def _redirect(
    trans: list[list[BTransition]], accepting: list[bool], gone: int, into: int
) -> tuple[list[list[BTransition]], list[bool]]:
    """Remove state ``gone``, sending its incoming edges to ``into`` (``into`` is initial if ``gone`` was)."""
    return _redirect_all(trans, accepting, {gone: into})


def simplify_buchi(
    trans: list[list[BTransition]], accepting: list[bool]
) -> tuple[list[list[BTransition]], list[bool]]:
    """Remove useless states, then merge equivalent ones until nothing changes.

    Both merges keep every state useful and reachable (merged states have the same successors),
    so the useless states are removed once.  A bisimulation quotient is already minimal for the
    bisimulation, so the loop stops as soon as the acyclic-twin merge finds nothing.
    """
    trans, accepting = _restrict(trans, accepting, _useful_states(trans, accepting))
    while True:
        trans, accepting, _ = _merge_bisimilar(trans, accepting)
        trans, accepting, twins = _merge_acyclic_twins(trans, accepting)
        if not twins:
            return trans, accepting


SMALL_TGBA_TRANSITIONS = 2000
"""TGBAs with at most this many transitions are degeneralised in two orders (the smaller kept)."""


def smallest_buchi(tgba: TGBA) -> tuple[list[list[BTransition]], list[bool]]:
    """Degeneralised and simplified Büchi automaton of ``tgba``, the smaller of two set orders.

    With two or more acceptance sets and at most :data:`SMALL_TGBA_TRANSITIONS` transitions, both
    ``0 … k-1`` and ``k-1 … 0`` are tried and the result with fewer states (then fewer
    transitions) is kept; larger automata use the first order only.
    """
    trans, accepting = simplify_buchi(*degeneralise(tgba))
    if tgba.n_sets < 2 or sum(len(ts) for ts in tgba.transitions) > SMALL_TGBA_TRANSITIONS:
        return trans, accepting
    other, other_accepting = simplify_buchi(*degeneralise(tgba, range(tgba.n_sets - 1, -1, -1)))
    size = (len(trans), sum(len(ts) for ts in trans))
    other_size = (len(other), sum(len(ts) for ts in other))
    return (other, other_accepting) if other_size < size else (trans, accepting)


class BuchiAutomaton:
    """A Büchi automaton over letters = frozensets of atom strings.

    ``graph`` is a :class:`networkx.DiGraph` on states ``0..n-1`` (node attribute ``accepting``),
    one edge per (source, target) with attribute ``guard`` (:class:`~rip_opt.symbolic.guards.Guard`);
    ``initial`` is the initial state, ``accepting`` the accepting states, ``atoms`` the atom strings
    of the formula.  A word is accepted iff some run visits an accepting state infinitely often.

    Parameters
    ----------
    graph : networkx.DiGraph
        States ``0..n-1`` with edge attribute ``guard``.
    initial : int
        The initial state.
    accepting : frozenset of int
        The accepting states.
    atoms : frozenset of str
        The atoms of the formula.
    formula : str
        The formula's text, for messages and DOT export.
    """

    def __init__(
        self,
        graph: nx.DiGraph,
        initial: int,
        accepting: frozenset[int],
        atoms: frozenset[str],
        formula: str = "",
    ) -> None:
        self.graph = graph
        self.initial = initial
        self.accepting = accepting
        self.atoms = atoms
        self.formula = formula

    @classmethod
    def from_masks(
        cls,
        trans: Sequence[Sequence[BTransition]],
        accepting: Sequence[bool],
        atoms: Sequence[str],
        formula: str = "",
    ) -> BuchiAutomaton:
        """Build from mask transitions (state 0 initial), one guard per (source, target)."""
        import networkx as nx

        graph = nx.DiGraph()
        for s in range(len(trans)):
            graph.add_node(s, accepting=bool(accepting[s]))
        factory = GuardFactory(atoms)
        edges: list[tuple[int, int, dict[str, Guard]]] = []
        for s, ts in enumerate(trans):
            if len({q for _, _, q in ts}) == len(ts):  # one cube per target (the usual case)
                edges.extend((s, q, {"guard": factory.cube_guard(pos, neg)}) for pos, neg, q in sorted(ts, key=_target))
                continue
            cubes: dict[int, list[MaskCube]] = {}
            for pos, neg, q in ts:
                cubes.setdefault(q, []).append((pos, neg))
            edges.extend((s, q, {"guard": factory.guard(cubes[q])}) for q in sorted(cubes))
        graph.add_edges_from(edges)
        accepting_set = frozenset(s for s in range(len(trans)) if accepting[s])
        return cls(graph, 0, accepting_set, frozenset(atoms), formula)

    @property
    def n_states(self) -> int:
        """Number of states."""
        return int(self.graph.number_of_nodes())

    @property
    def n_edges(self) -> int:
        """Number of (source, target) edges."""
        return int(self.graph.number_of_edges())

    def guard(self, source: int, target: int) -> Guard:
        """The guard of edge ``source → target`` (``false`` when there is no edge)."""
        data = self.graph.get_edge_data(source, target)
        return Guard.false() if data is None else data["guard"]

    def successors(self, state: int, letter: Letter) -> list[int]:
        """States reachable from ``state`` by reading ``letter``."""
        return [
            q for q in self.graph.successors(state) if self.graph.edges[state, q]["guard"].satisfied_by(letter)
        ]

    def accepts(self, prefix: Sequence[Letter], cycle: Sequence[Letter]) -> bool:
        """Whether the lasso word ``prefix · cycle^ω`` is accepted.

        Product of the automaton with the lasso positions ``0..|prefix|+|cycle|-1`` (the last
        position steps back to ``|prefix|``); the word is accepted iff a strongly connected
        component reachable from ``(initial, 0)`` holds a cycle through an accepting state.
        """
        from rip_opt.errors import RipOptError

        if len(cycle) == 0:
            raise RipOptError("the cycle of a lasso word must hold at least one letter")
        letters = [frozenset(letter) for letter in (*prefix, *cycle)]
        length = len(letters)

        def next_position(i: int) -> int:
            return i + 1 if i + 1 < length else len(prefix)

        nodes: dict[tuple[int, int], int] = {(self.initial, 0): 0}
        order = [(self.initial, 0)]
        succ: list[list[int]] = []
        done = 0
        while done < len(order):
            state, i = order[done]
            row = []
            for q in self.successors(state, letters[i]):
                key = (q, next_position(i))
                if key not in nodes:
                    nodes[key] = len(order)
                    order.append(key)
                row.append(nodes[key])
            succ.append(row)
            done += 1
        component = strongly_connected_components(succ)
        cyclic = nontrivial_components(succ, component)
        return any(component[k] in cyclic and order[k][0] in self.accepting for k in range(len(order)))

    def to_dot(self) -> str:
        """Graphviz text of the automaton (accepting states double circles, edges labelled by guards)."""
        lines = ["digraph buchi {", "  rankdir=LR;", '  init [shape=point, label=""];']
        for s in sorted(self.graph.nodes):
            shape = "doublecircle" if s in self.accepting else "circle"
            lines.append(f'  {s} [shape={shape}, label="{s}"];')
        lines.append(f"  init -> {self.initial};")
        for s, q in sorted(self.graph.edges):
            label = str(self.graph.edges[s, q]["guard"]).replace('"', '\\"')
            lines.append(f'  {s} -> {q} [label="{label}"];')
        lines.append("}")
        return "\n".join(lines) + "\n"

    def __repr__(self) -> str:
        return f"BuchiAutomaton({self.formula!r}, states={self.n_states}, edges={self.n_edges})"
