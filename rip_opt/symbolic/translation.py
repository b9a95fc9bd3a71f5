"""LTL → Büchi translation by the LTL2BA pipeline (Gastin & Oddoux, CAV 2001),
docs/concepts/symbolic-controller.md#from-formula-to-automaton.

    formula ──NNF──► rewriting (simplify_nnf) ──► very weak alternating automaton
            ──► generalised Büchi (transition-based) ──counter degeneralisation──► Büchi
            ──simplification──► BuchiAutomaton

Each stage applies the simplifications of its module; every one preserves the language.  On small
automata (at most ``SMALL_TGBA_TRANSITIONS`` TGBA transitions) the formula without rewriting is
translated too, and the smaller automaton (states, then transitions) is kept.
"""

from __future__ import annotations

import logging

from rip_opt.errors import LTLSyntaxError
from rip_opt.symbolic.alternating import build_vwaa
from rip_opt.symbolic.ast import Formula, atoms_of, format_formula, simplify_nnf, to_nnf
from rip_opt.symbolic.buchi import SMALL_TGBA_TRANSITIONS, BTransition, BuchiAutomaton, smallest_buchi
from rip_opt.symbolic.generalized import TGBA, build_small_tgba, build_tgba
from rip_opt.symbolic.parser import check_formula_limits, parse_ltl

logger = logging.getLogger(__name__)


def translate(formula: str | Formula) -> BuchiAutomaton:
    """The Büchi automaton of an LTL formula (text in docs/concepts/symbolic-controller.md#task-syntax syntax, or a
    parsed formula).

    Full LTL is accepted, negation and ``X`` included.  The automaton's ``atoms`` are the atoms of
    the formula; letters may hold other atoms, which no guard reads.

    Parameters
    ----------
    formula : str or Formula
        The formula, as text or parsed by :func:`parse_ltl`.

    Returns
    -------
    BuchiAutomaton
        The automaton (LTL2BA pipeline with its simplifications).

    Raises
    ------
    LTLSyntaxError
        When the text does not parse, or the formula is larger or deeper than the limits of
        :mod:`rip_opt.symbolic.parser` (``MAX_FORMULA_SIZE``, ``MAX_FORMULA_DEPTH``), checked
        before any translation.
    AutomatonTooLarge
        When the construction would combine more than
        :data:`~rip_opt.symbolic.alternating.MAX_VWAA_TRANSITIONS` or
        :data:`~rip_opt.symbolic.generalized.MAX_PRODUCT_TRANSITIONS` pairs in its products (it stops
        there, after a few seconds, instead of running for minutes).
    """
    if isinstance(formula, str):
        node = parse_ltl(formula)
    elif isinstance(formula, Formula):
        check_formula_limits(formula)
        node = formula
    else:
        raise LTLSyntaxError(
            f"translate expects an LTL formula (str or parsed Formula), got {type(formula).__name__}",
            repr(formula),
            1,
        )
    plain = to_nnf(node)
    nnf = simplify_nnf(plain)
    vwaa = build_vwaa(nnf)
    tgba = build_tgba(vwaa)
    trans, accepting = smallest_buchi(tgba)
    atoms = vwaa.atoms
    if nnf != plain and _n_transitions(tgba) <= SMALL_TGBA_TRANSITIONS:
        # rewriting almost always helps, but not always: on small automata, keep the smaller one
        other_vwaa = build_vwaa(plain)
        other = build_small_tgba(other_vwaa, SMALL_TGBA_TRANSITIONS)
        if other is not None:
            other_trans, other_accepting = smallest_buchi(other)
            if _size(other_trans) < _size(trans):
                trans, accepting, atoms = other_trans, other_accepting, other_vwaa.atoms
    text = format_formula(node)
    automaton = BuchiAutomaton.from_masks(trans, accepting, atoms, text)
    automaton.atoms = frozenset(atoms_of(node))
    logger.debug(
        "translated %s: VWAA %d states, TGBA %d states, Büchi %d states / %d edges",
        text, len(vwaa.states), tgba.n_states, automaton.n_states, automaton.n_edges,
    )
    return automaton


def _n_transitions(tgba: TGBA) -> int:
    return sum(len(ts) for ts in tgba.transitions)


def _size(trans: list[list[BTransition]]) -> tuple[int, int]:
    """(states, transitions) of a mask automaton, compared lexicographically."""
    return len(trans), sum(len(ts) for ts in trans)
