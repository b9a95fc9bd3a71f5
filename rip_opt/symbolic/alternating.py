"""Very weak alternating automaton (VWAA) of an LTL formula in negation normal form (Gastin–Oddoux).

States are the temporal subformulas (``X``, ``F``, ``G``, ``U``, ``R``; atoms that appear under ``X``
become states too).  A transition is ``(cube, e)``: read a letter satisfying ``cube`` and continue in
*all* states of the set ``e`` (the empty set is ``true``).  With ⊗ the pairwise conjunction
(cubes conjoined, target sets united, inconsistent cubes dropped) and ∪ the union:

    Δ(true) = {(⊤, ∅)}          Δ(false) = ∅           Δ(p) = {(p, ∅)}      Δ(!p) = {(!p, ∅)}
    Δ(ψ1 ∧ ψ2) = Δ(ψ1) ⊗ Δ(ψ2)  Δ(ψ1 ∨ ψ2) = Δ(ψ1) ∪ Δ(ψ2)
    Δ(X ψ) = {(⊤, e) | e ∈ ψ̄}
    Δ(ψ1 U ψ2) = Δ(ψ2) ∪ (Δ(ψ1) ⊗ {(⊤, {ψ1 U ψ2})})     Δ(F ψ) = Δ(ψ) ∪ {(⊤, {F ψ})}
    Δ(ψ1 R ψ2) = Δ(ψ2) ⊗ (Δ(ψ1) ∪ {(⊤, {ψ1 R ψ2})})     Δ(G ψ) = Δ(ψ) ⊗ {(⊤, {G ψ})}

where ψ̄ is the disjunctive normal form over states (ψ̄1∧ψ2 = ψ̄1 ⊗ ψ̄2, ψ̄1∨ψ2 = ψ̄1 ∪ ψ̄2, and
{{ψ}} for a state ψ).  The initial configurations are φ̄.  A run is accepting when no branch stays
forever in an ``U``/``F`` state; those states are the *eventualities*.  Every δ(q) is kept free of
dominated transitions: ``(α, e)`` is dropped when some ``(α', e')`` has ``α ⇒ α'`` and ``e' ⊆ e``.

Cubes are bit masks ``(pos, neg)`` over the atom list; state sets are bit masks over the state list.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rip_opt.errors import AutomatonTooLarge
from rip_opt.symbolic.ast import (
    And,
    Atom,
    FalseConst,
    Finally,
    Formula,
    Globally,
    Next,
    Not,
    Or,
    Release,
    TrueConst,
    Until,
    atoms_of,
)

#: Most pairs the products of one VWAA construction may combine before it stops with
#: :class:`~rip_opt.errors.AutomatonTooLarge`.  The 94 published pattern formulas and the benchmark
#: families combine at most 560 (``GF a1 & … & GF a8``, whose ``G`` conjuncts the rewriting merges);
#: ``G(F a1 & … & F a40)`` would need 2⁴⁰.
MAX_VWAA_TRANSITIONS = 20_000


class TranslationBudget:
    """How many pairs a construction may still combine in its products; :meth:`spend` raises once it is used up.

    One instance belongs to one construction (it is a counter, not shared state).
    """

    def __init__(self, limit: int, what: str) -> None:
        self.limit = limit
        self.left = limit
        self.what = what

    def spend(self, n: int) -> None:
        self.left -= n
        if self.left < 0:
            raise AutomatonTooLarge(
                f"the {self.what} of this formula needs more than {self.limit:,} product pairs, so the "
                "translation was stopped; split the formula into smaller ones, or plan the task with "
                "SymbolicController(..., method='lazy'), which builds only the states its search visits")


ATransition = tuple[int, int, int]
"""``(pos, neg, targets)``: cube as atom bit masks, conjunction of target states as a state bit mask."""


def minimal_transitions(transitions: Iterable[ATransition]) -> list[ATransition]:
    """Drop inconsistent and dominated transitions: ``(p, n, e)`` goes if some other has a subset of each."""
    unique = sorted(
        {t for t in transitions if not (t[0] & t[1])},
        key=lambda t: (t[0].bit_count() + t[1].bit_count() + t[2].bit_count(), t),
    )
    kept: list[ATransition] = []
    for pos, neg, to in unique:
        if not any(
            (p & ~pos) == 0 and (n & ~neg) == 0 and (e & ~to) == 0 for p, n, e in kept
        ):
            kept.append((pos, neg, to))
    return kept


def product(left: list[ATransition], right: list[ATransition]) -> list[ATransition]:
    """``left ⊗ right``: pairwise conjunction, inconsistent cubes dropped (no domination pruning)."""
    out = set()
    for p1, n1, e1 in left:
        for p2, n2, e2 in right:
            pos, neg = p1 | p2, n1 | n2
            if not (pos & neg):
                out.add((pos, neg, e1 | e2))
    return list(out)


@dataclass(frozen=True)
class VWAA:
    """A very weak alternating automaton with bit-mask transitions.

    ``states[i]`` is the formula of state ``i``; ``delta[i]`` its transitions; ``initial`` the
    initial configurations (state masks); ``eventualities`` the indices of ``U``/``F`` states.
    """

    atoms: tuple[str, ...]
    states: tuple[Formula, ...]
    delta: tuple[tuple[ATransition, ...], ...]
    initial: tuple[int, ...]
    eventualities: tuple[int, ...]


class _Builder:
    def __init__(self, atoms: tuple[str, ...], budget: TranslationBudget) -> None:
        self.atoms = atoms
        self.budget = budget
        self.atom_bit = {atom: 1 << i for i, atom in enumerate(atoms)}
        self.states: list[Formula] = []
        self.index: dict[Formula, int] = {}
        self.memo: dict[Formula, list[ATransition]] = {}
        self.bar_memo: dict[Formula, list[int]] = {}

    def state(self, node: Formula) -> int:
        if node not in self.index:
            self.index[node] = len(self.states)
            self.states.append(node)
        return self.index[node]

    def bar(self, node: Formula) -> list[int]:
        """ψ̄: the configurations (state masks) of ``node`` read as a positive Boolean formula."""
        cached = self.bar_memo.get(node)
        if cached is not None:
            return cached
        if isinstance(node, TrueConst):
            result = [0]
        elif isinstance(node, FalseConst):
            result = []
        elif isinstance(node, And):
            result = sorted({a | b for a in self.bar(node.left) for b in self.bar(node.right)})
        elif isinstance(node, Or):
            result = sorted(set(self.bar(node.left)) | set(self.bar(node.right)))
        else:
            result = [1 << self.state(node)]
        self.bar_memo[node] = result
        return result

    def product(self, left: list[ATransition], right: list[ATransition]) -> list[ATransition]:
        """:func:`product`, its ``|left| · |right|`` pairs charged to the budget before they are built."""
        self.budget.spend(len(left) * len(right))
        return product(left, right)

    def delta(self, node: Formula) -> list[ATransition]:
        """Δ(node) as a minimal list of transitions."""
        cached = self.memo.get(node)
        if cached is not None:
            return cached
        result = minimal_transitions(self._delta(node))
        self.memo[node] = result
        return result

    def _delta(self, node: Formula) -> list[ATransition]:
        if isinstance(node, TrueConst):
            return [(0, 0, 0)]
        if isinstance(node, FalseConst):
            return []
        if isinstance(node, Atom):
            return [(self.atom_bit[node.name], 0, 0)]
        if isinstance(node, Not):
            if not isinstance(node.operand, Atom):
                raise ValueError(f"formula is not in negation normal form: {node}")
            return [(0, self.atom_bit[node.operand.name], 0)]
        if isinstance(node, And):
            return self.product(self.delta(node.left), self.delta(node.right))
        if isinstance(node, Or):
            return self.delta(node.left) + self.delta(node.right)
        if isinstance(node, Next):
            return [(0, 0, mask) for mask in self.bar(node.operand)]
        stay = [(0, 0, 1 << self.state(node))]
        if isinstance(node, Until):
            return self.delta(node.right) + self.product(self.delta(node.left), stay)
        if isinstance(node, Finally):
            return self.delta(node.operand) + stay
        if isinstance(node, Release):
            return self.product(self.delta(node.right), self.delta(node.left) + stay)
        if isinstance(node, Globally):
            return self.product(self.delta(node.operand), stay)
        raise ValueError(f"formula is not in negation normal form: {node}")


def build_vwaa(nnf: Formula, max_transitions: int = MAX_VWAA_TRANSITIONS) -> VWAA:
    """The VWAA of a formula in negation normal form (states reachable from φ̄ only).

    Raises :class:`~rip_opt.errors.AutomatonTooLarge` when its products would combine more than
    ``max_transitions`` pairs of transitions.
    """
    atoms = tuple(sorted(atoms_of(nnf)))
    builder = _Builder(atoms, TranslationBudget(max_transitions, "alternating automaton"))
    initial = builder.bar(nnf)
    delta: list[tuple[ATransition, ...]] = []
    done = 0
    while done < len(builder.states):  # δ of a state may register new states
        delta.append(tuple(builder.delta(builder.states[done])))
        done += 1
    eventualities = tuple(
        i for i, node in enumerate(builder.states) if isinstance(node, (Until, Finally))
    )
    return VWAA(atoms, tuple(builder.states), tuple(delta), tuple(initial), eventualities)
