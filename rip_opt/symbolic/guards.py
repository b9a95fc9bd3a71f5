"""Transition guards: disjunctions of cubes (conjunctions of literals) kept as antichains.

A letter is the frozenset of atom strings that are true.  A cube ``c`` is satisfied by letter ``σ``
iff every positive literal's atom is in ``σ`` and no negated literal's atom is.  A guard is a set of
cubes read as their disjunction, stored as an *antichain*: no cube implies another (the weaker
cube, with fewer literals, is kept).  The operations are

    G1 ∪ G2 = min(G1 ∪ G2),      G1 ⊗ G2 = min{ c1 ∧ c2 | c1 ∈ G1, c2 ∈ G2, c1 ∧ c2 consistent },

where ``min`` keeps the minimal cubes (a cube holding ``p`` and ``!p`` is dropped by ⊗).
:meth:`Guard.simplified` also merges ``(c ∧ p) ∨ (c ∧ !p)`` into ``c`` until nothing changes.

The translator works on the bit-mask form of a cube, ``(pos, neg)`` with bit ``i`` standing for
atom ``i`` of a fixed atom list; :func:`guard_from_masks` converts back.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

MaskCube = tuple[int, int]
"""A cube as bit masks ``(positive atoms, negated atoms)`` over an atom list."""


@dataclass(frozen=True, order=True)
class Literal:
    """An atom (``positive``) or its negation."""

    atom: str
    positive: bool = True

    def satisfied_by(self, letter: frozenset[str]) -> bool:
        """Whether the literal holds in ``letter``."""
        return (self.atom in letter) == self.positive

    def negated(self) -> Literal:
        """The complementary literal."""
        return Literal(self.atom, not self.positive)

    def __str__(self) -> str:
        return self.atom if self.positive else "!" + self.atom


@dataclass(frozen=True)
class Cube:
    """A conjunction of literals; the empty cube is ``true``."""

    literals: frozenset[Literal] = frozenset()

    @property
    def positive(self) -> frozenset[str]:
        """Atoms that must be true."""
        return frozenset(lit.atom for lit in self.literals if lit.positive)

    @property
    def negative(self) -> frozenset[str]:
        """Atoms that must be false."""
        return frozenset(lit.atom for lit in self.literals if not lit.positive)

    def is_consistent(self) -> bool:
        """False when the cube holds some ``p`` and ``!p``."""
        return not (self.positive & self.negative)

    def implies(self, other: Cube) -> bool:
        """``self ⇒ other``: every literal of ``other`` is in ``self``."""
        return other.literals <= self.literals

    def conjoin(self, other: Cube) -> Cube:
        """The cube ``self ∧ other`` (possibly inconsistent)."""
        return Cube(self.literals | other.literals)

    def satisfied_by(self, letter: frozenset[str]) -> bool:
        """Whether every literal holds in ``letter``."""
        return all(lit.satisfied_by(letter) for lit in self.literals)

    def __str__(self) -> str:
        if not self.literals:
            return "true"
        return " & ".join(str(lit) for lit in sorted(self.literals, key=lambda lit: (lit.atom, lit.positive)))


def _minimal(cubes: Iterable[Cube]) -> frozenset[Cube]:
    """The antichain of minimal cubes: a cube that implies another (is stronger) is dropped."""
    unique = sorted(set(cubes), key=lambda cube: len(cube.literals))
    kept: list[Cube] = []
    for cube in unique:
        if not any(cube.implies(other) for other in kept):
            kept.append(cube)
    return frozenset(kept)


@dataclass(frozen=True)
class Guard:
    """A disjunction of cubes stored as an antichain (``cubes`` empty means ``false``)."""

    cubes: frozenset[Cube] = frozenset()

    def __post_init__(self) -> None:
        consistent = [cube for cube in self.cubes if cube.is_consistent()]
        object.__setattr__(self, "cubes", _minimal(consistent))

    @classmethod
    def _of_minimal(cls, cubes: frozenset[Cube]) -> Guard:
        """A guard from cubes already known consistent and pairwise non-implying (no re-check)."""
        guard = object.__new__(cls)
        object.__setattr__(guard, "cubes", cubes)
        return guard

    @staticmethod
    def true() -> Guard:
        """The guard satisfied by every letter."""
        return Guard(frozenset({Cube()}))

    @staticmethod
    def false() -> Guard:
        """The guard satisfied by no letter."""
        return Guard(frozenset())

    @staticmethod
    def literal(atom: str, positive: bool = True) -> Guard:
        """The guard of a single literal."""
        return Guard(frozenset({Cube(frozenset({Literal(atom, positive)}))}))

    def __or__(self, other: Guard) -> Guard:
        return Guard(self.cubes | other.cubes)

    def __and__(self, other: Guard) -> Guard:
        return Guard(frozenset(a.conjoin(b) for a in self.cubes for b in other.cubes))

    def is_true(self) -> bool:
        """Whether the empty cube (``true``) is one of the cubes."""
        return Cube() in self.cubes

    def is_false(self) -> bool:
        """Whether there is no cube."""
        return not self.cubes

    def satisfied_by(self, letter: frozenset[str]) -> bool:
        """Whether some cube holds in ``letter`` (a frozenset of the atoms that are true)."""
        return any(cube.satisfied_by(letter) for cube in self.cubes)

    def simplified(self) -> Guard:
        """An equivalent guard with ``(c ∧ p) ∨ (c ∧ !p)`` merged into ``c`` until no merge applies."""
        cubes = set(self.cubes)
        changed = True
        while changed:
            changed = False
            for cube in sorted(cubes, key=str):  # fixed order: the same guard text in every run
                for lit in sorted(cube.literals):
                    partner = Cube((cube.literals - {lit}) | {lit.negated()})
                    if partner in cubes:
                        cubes.add(Cube(cube.literals - {lit}))
                        changed = True
                        break
                if changed:
                    break
            cubes = set(_minimal(cubes))
        return Guard(frozenset(cubes))

    def sorted_cubes(self) -> list[Cube]:
        """The cubes in a deterministic order (fewest literals first, then text)."""
        return sorted(self.cubes, key=lambda cube: (len(cube.literals), str(cube)))

    def __str__(self) -> str:
        if not self.cubes:
            return "false"
        parts = [str(cube) for cube in self.sorted_cubes()]
        if len(parts) == 1:
            return parts[0]
        return " | ".join(f"({part})" if " & " in part else part for part in parts)


def cube_from_masks(pos: int, neg: int, atoms: Sequence[str]) -> Cube:
    """The cube whose bit ``i`` in ``pos`` / ``neg`` stands for ``atoms[i]`` / ``!atoms[i]``."""
    literals = set()
    for index, atom in enumerate(atoms):
        bit = 1 << index
        if pos & bit:
            literals.add(Literal(atom, True))
        if neg & bit:
            literals.add(Literal(atom, False))
    return Cube(frozenset(literals))


def minimal_mask_cubes(cubes: Iterable[MaskCube]) -> list[MaskCube]:
    """The antichain of consistent minimal mask cubes: ``(p, n)`` goes if some ``(p', n')`` has ``p' ⊆ p, n' ⊆ n``.

    Cubes are taken by increasing number of literals, so a kept cube is never implied by a later one.
    """
    ordered = sorted(
        {(p, n) for p, n in cubes if not (p & n)}, key=lambda c: ((c[0] | c[1]).bit_count(), c)
    )
    kept: list[MaskCube] = []
    for pos, neg in ordered:
        for p, n in kept:
            if not (p & ~pos) and not (n & ~neg):
                break
        else:
            kept.append((pos, neg))
    return kept


def simplify_mask_cubes(cubes: Iterable[MaskCube]) -> list[MaskCube]:
    """Minimal cubes with ``(c ∧ p) ∨ (c ∧ ¬p)`` merged into ``c`` until no merge applies (bit-mask form).

    Each pass merges every complementary pair it finds and takes the antichain again; the
    disjunction is unchanged at every step, and the number of literals strictly drops, so it ends.
    """
    current = minimal_mask_cubes(cubes)
    while len(current) > 1:
        present = set(current)
        merged: list[MaskCube] = []
        for pos, neg in current:
            lits = pos | neg
            while lits:
                bit = lits & -lits
                lits ^= bit
                partner = (pos & ~bit, neg | bit) if pos & bit else (pos | bit, neg & ~bit)
                if partner in present:
                    merged.append((pos & ~bit, neg & ~bit))
        if not merged:
            break
        current = minimal_mask_cubes(current + merged)
    return current


class GuardFactory:
    """Builds the guards of one automaton from mask cubes, memoised per cube set, cube and literal.

    One factory serves one atom list; equal cube sets (frequent: many edges of a product-shaped
    automaton read the same condition) share one :class:`Guard` object.
    """

    def __init__(self, atoms: Sequence[str]) -> None:
        self.atoms = tuple(atoms)
        self._literals: dict[tuple[int, bool], Literal] = {}
        self._cubes: dict[MaskCube, Cube] = {}
        self._guards: dict[frozenset[MaskCube], Guard] = {}
        self._single: dict[MaskCube, Guard] = {}

    def _literal(self, bit: int, positive: bool) -> Literal:
        key = (bit, positive)
        literal = self._literals.get(key)
        if literal is None:
            literal = Literal(self.atoms[bit.bit_length() - 1], positive)
            self._literals[key] = literal
        return literal

    def cube(self, pos: int, neg: int) -> Cube:
        """The :class:`Cube` of ``(pos, neg)`` (the same as :func:`cube_from_masks`)."""
        key = (pos, neg)
        cube = self._cubes.get(key)
        if cube is None:
            literals = []
            for mask, positive in ((pos, True), (neg, False)):
                while mask:
                    bit = mask & -mask
                    mask ^= bit
                    literals.append(self._literal(bit, positive))
            cube = Cube(frozenset(literals))
            self._cubes[key] = cube
        return cube

    def cube_guard(self, pos: int, neg: int) -> Guard:
        """The guard of the single cube ``(pos, neg)`` (``false`` if it is inconsistent)."""
        key = (pos, neg)
        guard = self._single.get(key)
        if guard is None:
            guard = Guard.false() if pos & neg else Guard._of_minimal(frozenset({self.cube(pos, neg)}))
            self._single[key] = guard
        return guard

    def guard(self, cubes: Iterable[MaskCube]) -> Guard:
        """The simplified guard of the disjunction of ``cubes`` (same result as :func:`guard_from_masks`)."""
        key = frozenset(cubes)
        guard = self._guards.get(key)
        if guard is None:
            simple = simplify_mask_cubes(key) if len(key) > 1 else minimal_mask_cubes(key)
            guard = Guard._of_minimal(frozenset(self.cube(pos, neg) for pos, neg in simple))
            self._guards[key] = guard
        return guard


def guard_from_masks(cubes: Iterable[MaskCube], atoms: Sequence[str]) -> Guard:
    """The guard (simplified antichain) of mask cubes over ``atoms``."""
    return GuardFactory(atoms).guard(cubes)
