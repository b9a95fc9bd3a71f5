"""Transition-based generalised Büchi automaton (TGBA) of a VWAA, with the LTL2BA simplifications.

A TGBA state is a set ``e`` of VWAA states (a conjunction).  Its transitions are the products

    δ(e) = ⊗_{q ∈ e} δ(q)        (δ(∅) = {(⊤, ∅)}),

and there is one acceptance set per eventuality ``ψ_j`` (a ``U``/``F`` state): a transition
``(e, α, e')`` is in ``T_j`` iff ``ψ_j ∉ e'`` or some ``(β, e'') ∈ δ(ψ_j)`` has ``α ⇒ β`` and
``e'' ⊆ e' \\ {ψ_j}`` (the eventuality was fulfilled on this step).  A run is accepting when it
takes transitions of every ``T_j`` infinitely often.

Simplifications (Gastin & Oddoux, CAV 2001), all language-preserving:

* on the fly: a transition ``(α, e', A)`` is dropped when another ``(α', e'', A)`` from the same
  state has ``α ⇒ α'`` and ``e'' ⊆ e'`` (same acceptance sets);
* states without transitions and the transitions into them are removed;
* inside a strongly connected component (SCC) whose internal transitions miss some ``T_j`` no run
  can be accepting, so the marks there are cleared;
* a transition is dropped when another one to the same target has a weaker cube and a superset of
  its acceptance sets;
* states with the same transitions (up to the states being merged) are merged, by partition
  refinement to the coarsest such equivalence.
"""

from __future__ import annotations

from dataclasses import dataclass

from rip_opt.symbolic.alternating import VWAA, ATransition, TranslationBudget
from rip_opt.symbolic.sccs import strongly_connected_components

GTransition = tuple[int, int, int, int]
"""``(pos, neg, target, acceptance)``: cube masks, target state index, acceptance-set bit mask."""


@dataclass(frozen=True)
class TGBA:
    """States ``0..n-1`` with transition lists, initial states and ``n_sets`` acceptance sets."""

    atoms: tuple[str, ...]
    transitions: tuple[tuple[GTransition, ...], ...]
    initial: tuple[int, ...]
    n_sets: int

    @property
    def n_states(self) -> int:
        return len(self.transitions)


class AcceptanceLabeller:
    """The acceptance sets of VWAA-product transitions, ``T_j`` membership as defined above.

    ``labeller(pos, neg, to)`` is the bit mask of the ``j`` with ``(pos, neg) → to`` in ``T_j``;
    only the eventualities that ``to`` keeps are tested against their own transitions.
    """

    def __init__(self, vwaa: VWAA) -> None:
        self.all_sets = (1 << len(vwaa.eventualities)) - 1
        self.eventuality_states = 0
        self._checks: dict[int, tuple[int, tuple[ATransition, ...]]] = {}
        for j, state in enumerate(vwaa.eventualities):
            self.eventuality_states |= 1 << state
            self._checks[1 << state] = (1 << j, vwaa.delta[state])

    def __call__(self, pos: int, neg: int, to: int) -> int:
        present = to & self.eventuality_states
        mask = self.all_sets
        while present:  # only eventualities kept in the target can miss their set
            state_bit = present & -present
            present ^= state_bit
            set_bit, delta = self._checks[state_bit]
            rest = to ^ state_bit
            for bpos, bneg, bto in delta:
                if not (bpos & ~pos) and not (bneg & ~neg) and not (bto & ~rest):
                    break
            else:
                mask ^= set_bit
        return mask


def _acceptance(vwaa: VWAA, pos: int, neg: int, to: int) -> int:
    """Bit mask of the acceptance sets ``T_j`` the transition ``(pos, neg) → to`` belongs to."""
    return AcceptanceLabeller(vwaa)(pos, neg, to)


#: Most pairs (partial product × one state's transitions) :func:`build_tgba` may combine before it
#: stops with :class:`~rip_opt.errors.AutomatonTooLarge`.  Pick-and-place-7
#: (``∧_{i ≤ 7} F(grasp(mi) & F release(mi, li))``) combines 0.52 million and translates in about 3 s,
#: ``GF a1 & … & GF a8`` 1.37 million, ``F a1 & … & F a12`` 1.05 million; pick-and-place-8 would take
#: half a minute and pick-and-place-9 minutes, so they are refused after a few seconds instead.
MAX_PRODUCT_TRANSITIONS = 1_500_000


def _product_transitions(vwaa: VWAA, conf: int, work: TranslationBudget | None = None) -> list[ATransition]:
    """⊗ of δ(q) over the states ``q`` of configuration ``conf`` (duplicates removed at each step).

    Every pair a partial product combines is charged to ``work`` (when given) before it is built, so a
    single configuration whose product explodes (``F a1 & … & F a40``: 2⁴⁰ products) stops the
    translation too.
    """
    partial: set[ATransition] = {(0, 0, 0)}
    state = 0
    remaining = conf
    while remaining:
        if remaining & 1:
            if work is not None:
                work.spend(len(partial) * len(vwaa.delta[state]))
            step: set[ATransition] = set()
            for p1, n1, e1 in partial:
                for p2, n2, e2 in vwaa.delta[state]:
                    pos, neg = p1 | p2, n1 | n2
                    if not (pos & neg):
                        step.add((pos, neg, e1 | e2))
            partial = step
            if not partial:
                return []
        remaining >>= 1
        state += 1
    return list(partial)


def _prune_dominated_on_the_fly(
    transitions: list[tuple[int, int, int, int]],
) -> list[tuple[int, int, int, int]]:
    """Drop ``(p, n, e, A)`` when another ``(p', n', e', A)`` has ``p' ⊆ p``, ``n' ⊆ n``, ``e' ⊆ e``.

    Only transitions with the same acceptance sets are compared (grouped first); within a group
    they are taken by increasing size, so a kept transition is never dominated by a later one.
    """
    groups: dict[int, list[tuple[int, int, int]]] = {}
    for pos, neg, to, acc in set(transitions):
        groups.setdefault(acc, []).append((pos, neg, to))
    kept: list[tuple[int, int, int, int]] = []
    for acc in sorted(groups):
        group = groups[acc]
        if len(group) == 1:
            pos, neg, to = group[0]
            kept.append((pos, neg, to, acc))
            continue
        group.sort(key=lambda t: ((t[0] | t[1]).bit_count() + t[2].bit_count(), t))
        mine: list[tuple[int, int, int]] = []
        for pos, neg, to in group:
            for p, n, e in mine:
                if not (p & ~pos) and not (n & ~neg) and not (e & ~to):
                    break
            else:
                mine.append((pos, neg, to))
        kept.extend((pos, neg, to, acc) for pos, neg, to in mine)
    return kept


def build_tgba(vwaa: VWAA, max_work: int | None = None) -> TGBA:
    """The simplified TGBA of ``vwaa`` (states reachable from the initial configurations).

    Raises :class:`~rip_opt.errors.AutomatonTooLarge` once more than ``max_work`` pairs of the
    configuration products (partial products included) would be combined (default
    :data:`MAX_PRODUCT_TRANSITIONS`).
    """
    limit = MAX_PRODUCT_TRANSITIONS if max_work is None else max_work
    tgba = _build(vwaa, None, TranslationBudget(limit, "explicit automaton"))
    assert tgba is not None
    return tgba


def build_small_tgba(vwaa: VWAA, max_transitions: int) -> TGBA | None:
    """:func:`build_tgba`, or ``None`` as soon as the construction exceeds ``max_transitions``."""
    return _build(vwaa, max_transitions, TranslationBudget(MAX_PRODUCT_TRANSITIONS, "explicit automaton"))


def _build(vwaa: VWAA, max_transitions: int | None, work: TranslationBudget) -> TGBA | None:
    index: dict[int, int] = {}
    confs: list[int] = []
    raw: list[list[tuple[int, int, int, int]]] = []

    def lookup(conf: int) -> int:
        if conf not in index:
            index[conf] = len(confs)
            confs.append(conf)
        return index[conf]

    initial = [lookup(conf) for conf in vwaa.initial]
    label = AcceptanceLabeller(vwaa)
    budget = max_transitions
    done = 0
    while done < len(confs):
        conf = confs[done]
        labelled = [(pos, neg, to, label(pos, neg, to)) for pos, neg, to in _product_transitions(vwaa, conf, work)]
        kept = _prune_dominated_on_the_fly(labelled)
        if budget is not None:
            budget -= len(kept)
            if budget < 0:
                return None
        raw.append([(pos, neg, lookup(to), acc) for pos, neg, to, acc in kept])
        done += 1
    n_sets = len(vwaa.eventualities)
    transitions, initial = _simplify(raw, initial, n_sets)
    return TGBA(vwaa.atoms, transitions, tuple(initial), n_sets)


def _remove_dead(
    trans: list[list[GTransition]], initial: list[int]
) -> tuple[list[list[GTransition]], list[int]]:
    """Remove states without transitions (iteratively) and states unreachable from ``initial``."""
    alive = [True] * len(trans)
    changed = True
    while changed:
        changed = False
        for s, ts in enumerate(trans):
            if alive[s]:
                live = [t for t in ts if alive[t[2]]]
                if len(live) != len(ts):
                    trans[s] = live
                if not live:
                    alive[s] = False
                    changed = True
    seen: set[int] = set()
    stack = [s for s in initial if alive[s]]
    while stack:
        s = stack.pop()
        if s in seen:
            continue
        seen.add(s)
        stack.extend(t[2] for t in trans[s] if t[2] not in seen)
    order = sorted(seen)
    if len(order) == len(trans):  # nothing removed: the numbering stays
        return trans, list(dict.fromkeys(initial))
    renumber = {old: new for new, old in enumerate(order)}
    new_trans = [[(p, n, renumber[to], a) for p, n, to, a in trans[old]] for old in order]
    new_initial = list(dict.fromkeys(renumber[s] for s in initial if s in renumber))
    return new_trans, new_initial


def _normalise_acceptance(trans: list[list[GTransition]], n_sets: int) -> list[list[GTransition]]:
    """Clear the marks inside SCCs whose internal transitions miss some ``T_j`` (never accepting).

    Marks on transitions between SCCs are kept as computed: they steer the degeneralisation counter
    (a step that fulfils eventualities moves it forward), which keeps the Büchi automaton small.
    """
    full = (1 << n_sets) - 1
    succ = [[t[2] for t in ts] for ts in trans]
    component = strongly_connected_components(succ)
    covered: dict[int, int] = {}
    for s, ts in enumerate(trans):
        for _, _, to, acc in ts:
            if component[to] == component[s]:
                covered[component[s]] = covered.get(component[s], 0) | acc
    out = []
    for s, ts in enumerate(trans):
        c = component[s]
        if covered.get(c, 0) == full:
            out.append(ts)
            continue
        out.append([(p, n, to, 0) if component[to] == c else (p, n, to, acc) for p, n, to, acc in ts])
    return out


def _prune_same_target(ts: list[GTransition]) -> list[GTransition]:
    """Drop a transition when another to the same target has a weaker cube and ⊇ acceptance sets.

    Transitions are grouped by target, so only transitions into the same state are compared.
    """
    if len({t[2] for t in ts}) == len(ts):  # no two transitions share a target: nothing to drop
        return list(ts)
    groups: dict[int, list[tuple[int, int, int]]] = {}
    for pos, neg, to, acc in ts:
        group = groups.get(to)
        if group is None:
            groups[to] = [(pos, neg, acc)]
        elif (pos, neg, acc) not in group:
            group.append((pos, neg, acc))
    kept: list[GTransition] = []
    for to in sorted(groups):
        group = groups[to]
        if len(group) == 1:
            pos, neg, acc = group[0]
            kept.append((pos, neg, to, acc))
            continue
        group.sort(key=lambda t: ((t[0] | t[1]).bit_count(), -t[2].bit_count(), t))
        mine: list[tuple[int, int, int]] = []
        for pos, neg, acc in group:
            for p, n, a in mine:
                if not (p & ~pos) and not (n & ~neg) and not (acc & ~a):
                    break
            else:
                mine.append((pos, neg, acc))
        kept.extend((pos, neg, to, acc) for pos, neg, acc in mine)
    return kept


def _merge_equivalent(
    trans: list[list[GTransition]], initial: list[int]
) -> tuple[list[list[GTransition]], list[int], bool]:
    """Merge states with equal transition sets modulo the merge (coarsest stable partition)."""
    n = len(trans)
    block = [0] * n
    n_blocks = 1
    # (p, n, block, acc) packed into one int per transition: cheap signatures
    k = max((max(p, ng).bit_length() for ts in trans for p, ng, _, _ in ts), default=0)
    a_bits = max((a.bit_length() for ts in trans for _, _, _, a in ts), default=0)
    while True:
        signatures: dict[frozenset[int], int] = {}
        new_block = [0] * n
        for s in range(n):
            sig = frozenset(a | (p | (ng | block[to] << k) << k) << a_bits for p, ng, to, a in trans[s])
            new_block[s] = signatures.setdefault(sig, len(signatures))
        stable = len(signatures) == n_blocks
        block, n_blocks = new_block, len(signatures)
        if stable:
            break
    if n_blocks == n:
        return trans, initial, False
    representative: dict[int, int] = {}
    for s in range(n):
        representative.setdefault(block[s], s)
    merged = [
        _prune_same_target([(p, ng, block[to], a) for p, ng, to, a in trans[representative[b]]])
        for b in range(n_blocks)
    ]
    return merged, list(dict.fromkeys(block[s] for s in initial)), True


def _simplify(
    raw: list[list[GTransition]], initial: list[int], n_sets: int
) -> tuple[tuple[tuple[GTransition, ...], ...], list[int]]:
    trans, initial = _remove_dead([list(ts) for ts in raw], initial)
    while True:
        trans = _normalise_acceptance(trans, n_sets)
        trans = [_prune_same_target(ts) for ts in trans]
        trans, initial, changed = _merge_equivalent(trans, initial)
        if not changed:
            break
        trans, initial = _remove_dead(trans, initial)
    return tuple(tuple(ts) for ts in trans), initial
