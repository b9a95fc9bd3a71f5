"""Parser of the LTL syntax of docs/concepts/symbolic-controller.md#task-syntax (precedence climbing, no deep
recursion).

Grammar (lowest precedence first; ``->`` and the binary temporal operators associate to the right,
``<->`` to the left; ``|`` and ``&`` are associative and a chain of them is stored as a balanced
tree, which keeps long conjunctions shallow)::

    iff      := implies ( "<->" implies )*
    implies  := or ( "->" implies )?
    or       := and ( ("|" | "||") and )*
    and      := temporal ( ("&" | "&&") temporal )*
    temporal := unary ( ("U" | "R" | "V") temporal )?
    unary    := ("!" | "X" | "F" | "<>" | "G" | "[]") unary | primary
    primary  := "true" | "false" | atom | "(" iff ")"
    atom     := IDENT | "grasp" "(" IDENT ")" | "release" "(" IDENT "," IDENT ")"

A word made only of the letters ``X``, ``F``, ``G`` (``GF``, ``FG``, ``XX``) is read as that sequence of
unary operators.  The atom string of an action is canonical: ``release(m1, l1)`` with one space after the comma,
whatever spacing the input had.  Errors raise :class:`rip_opt.errors.LTLSyntaxError` with the
1-based column of the offending token and what was expected there.

Limits (checked before the formula is built, so nothing later in the pipeline recurses deeply):
at most :data:`MAX_FORMULA_SIZE` atoms and operators, nesting at most :data:`MAX_FORMULA_DEPTH`
deep, and at most :data:`MAX_FORMULA_TEXT` characters.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from rip_opt.errors import LTLSyntaxError
from rip_opt.symbolic.ast import (
    FALSE,
    TRUE,
    And,
    Atom,
    Finally,
    Formula,
    Globally,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Release,
    Until,
    expanded_size,
)

ACTION_ARITY: dict[str, int] = {"grasp": 1, "release": 2}
"""Action predicates and their number of arguments (object, then region for ``release``)."""

MAX_EXPANDED_SIZE = 5_000
"""Largest size the formula may reach once ``->`` and ``<->`` are expanded into ``! & |``
(:func:`rip_opt.symbolic.ast.expanded_size`; each ``<->`` copies both of its sides, so nesting
them grows the formula exponentially).  Checked after parsing, before any translation."""

MAX_FORMULA_TEXT = 100_000
"""Longest formula text accepted (characters), checked before tokenising."""

_KEYWORDS = {"true", "false", "X", "F", "G", "U", "R", "V"}
_UNARY_LETTERS = {"X", "F", "G"}
_SYMBOLS = ("<->", "->", "&&", "||", "<>", "[]", "&", "|", "!", "(", ")", ",")


@dataclass(frozen=True)
class Token:
    """A lexical token: ``kind`` is ``ident``, ``end`` or the operator text; ``column`` is 1-based."""

    kind: str
    text: str
    column: int


def tokenize(text: str) -> list[Token]:
    """Split ``text`` into tokens (identifiers, operators), ending with an ``end`` token."""
    tokens: list[Token] = []
    i = 0
    while i < len(text):
        char = text[i]
        if char.isspace():
            i += 1
            continue
        if char.isalpha() or char == "_":
            start = i
            while i < len(text) and (text[i].isalnum() or text[i] == "_"):
                i += 1
            word = text[start:i]
            if len(word) > 1 and set(word) <= _UNARY_LETTERS:  # "GF a" is "G F a"
                tokens.extend(Token(letter, letter, start + 1 + k) for k, letter in enumerate(word))
                continue
            kind = word if word in _KEYWORDS else "ident"
            tokens.append(Token(kind, word, start + 1))
            continue
        for symbol in _SYMBOLS:
            if text.startswith(symbol, i):
                tokens.append(Token(symbol, symbol, i + 1))
                i += len(symbol)
                break
        else:
            raise LTLSyntaxError(
                f"unexpected character {char!r}; expected an atom, a constant, an operator "
                "(! & && | || -> <-> X F <> G [] U R V) or a parenthesis",
                text,
                i + 1,
            )
    tokens.append(Token("end", "", len(text) + 1))
    return tokens


_NORMALISE = {"&&": "&", "||": "|", "<>": "F", "[]": "G", "V": "R"}

# Binary operators: precedence (higher binds tighter) and whether they associate to the right.
_BINARY: dict[str, tuple[int, bool]] = {
    "<->": (0, False),
    "->": (1, True),
    "|": (2, False),
    "&": (3, False),
    "U": (4, True),
    "R": (4, True),
}
_UNARY: dict[str, Callable[[Formula], Formula]] = {"!": Not, "X": Next, "F": Finally, "G": Globally}

MAX_FORMULA_DEPTH = 100
"""Deepest nesting a formula may have: parentheses, unary operators (``! X F G``) and right-nested
``->``, ``U``, ``R`` count one level each (a chain ``a & b & …`` or ``a | b | …`` is stored as a
balanced tree and counts its height, about log2 of its length).  Deeper formulas are rejected
with :class:`rip_opt.errors.LTLSyntaxError` before any translation."""

MAX_FORMULA_SIZE = 2000
"""Most atoms, constants and operators a formula may hold (an action atom counts one).  Larger
formulas are rejected with :class:`rip_opt.errors.LTLSyntaxError` before parsing them."""


def _limit_error(message: str, text: str, column: int) -> LTLSyntaxError:
    """An :class:`LTLSyntaxError` for a formula beyond a limit, quoting at most 80 characters of it.

    The message points into the quoted excerpt; ``formula`` and ``column`` of the error are those
    of the whole text.
    """
    if len(text) <= 80:
        return LTLSyntaxError(message, text, column)
    start = max(0, column - 41)
    excerpt = ("…" if start else "") + text[start : start + 80] + ("…" if start + 80 < len(text) else "")
    error = LTLSyntaxError(
        f"{message} (character {column} of {len(text)})", excerpt, column - start + (1 if start else 0)
    )
    error.formula, error.column = text, column
    return error


def _balanced(kind: Callable[[Formula, Formula], Formula], operands: list[Formula]) -> Formula:
    """``o1 op o2 op … op on`` of an associative operator as a balanced tree (left half first)."""
    if len(operands) == 1:
        return operands[0]
    middle = (len(operands) + 1) // 2
    return kind(_balanced(kind, operands[:middle]), _balanced(kind, operands[middle:]))


class _Parser:
    """Precedence-climbing parser over the token list of one formula.

    Recursion happens only at parentheses and right-associative operators, each bounded by
    :data:`MAX_FORMULA_DEPTH`; prefix operators and ``&``/``|`` chains are read in loops.
    """

    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = tokenize(text)
        self.pos = 0
        self.depth = 0

    def peek(self) -> Token:
        return self.tokens[self.pos]

    def kind(self) -> str:
        token = self.peek()
        return _NORMALISE.get(token.kind, token.kind)

    def advance(self) -> Token:
        token = self.tokens[self.pos]
        self.pos += 1
        return token

    def fail(self, expected: str) -> LTLSyntaxError:
        token = self.peek()
        found = "the end of the formula" if token.kind == "end" else repr(token.text)
        return LTLSyntaxError(f"expected {expected}, found {found}", self.text, token.column)

    def expect(self, kind: str, expected: str) -> Token:
        if self.peek().kind != kind:
            raise self.fail(expected)
        return self.advance()

    def enter(self, token: Token) -> None:
        """One nesting level deeper at ``token``; past :data:`MAX_FORMULA_DEPTH` the formula is refused."""
        self.depth += 1
        if self.depth > MAX_FORMULA_DEPTH:
            raise _limit_error(
                f"the formula nests deeper than {MAX_FORMULA_DEPTH} levels here (parentheses, ! X F G "
                "and right-nested -> U R count one level each); write it with less nesting, e.g. split "
                "the task into conjuncts",
                self.text,
                token.column,
            )

    def check_size(self) -> None:
        """Refuse formulas with more than :data:`MAX_FORMULA_SIZE` atoms, constants and operators."""
        count, column = 0, 0
        index = 0
        while index < len(self.tokens):
            token = self.tokens[index]
            index += 1
            if token.kind in ("(", ")", ",", "end"):
                continue
            if token.kind == "ident" and token.text in ACTION_ARITY and self.tokens[index].kind == "(":
                while self.tokens[index].kind not in (")", "end"):
                    index += 1  # the arguments of an action belong to its one atom
                index += 1
            count += 1
            if count == MAX_FORMULA_SIZE + 1:
                column = token.column
        if count > MAX_FORMULA_SIZE:
            raise _limit_error(
                f"the formula has {count} atoms and operators, more than {MAX_FORMULA_SIZE} (the limit is "
                "reached here); split the task into smaller ones",
                self.text,
                column,
            )

    def parse(self) -> Formula:
        if self.peek().kind == "end":
            raise self.fail("a formula")
        self.check_size()
        node = self.expression(0)
        if self.peek().kind != "end":
            raise self.fail("a binary operator (& | -> <-> U R) or the end of the formula")
        _check_expansion(node, self.text)
        return node

    def expression(self, min_precedence: int) -> Formula:
        """Operators of precedence ≥ ``min_precedence`` around unary operands (precedence climbing)."""
        node = self.unary()
        while True:
            kind = self.kind()
            entry = _BINARY.get(kind)
            if entry is None or entry[0] < min_precedence:
                return node
            precedence, right_assoc = entry
            if kind in ("&", "|"):  # an associative chain, read in a loop and stored balanced
                operands = [node]
                while self.kind() == kind:
                    self.advance()
                    operands.append(self.expression(precedence + 1))
                node = _balanced(And if kind == "&" else Or, operands)
                continue
            token = self.advance()
            if right_assoc:
                self.enter(token)
                right = self.expression(precedence)
                self.depth -= 1
            else:
                right = self.expression(precedence + 1)
            if kind == "<->":
                node = Iff(node, right)
            elif kind == "->":
                node = Implies(node, right)
            elif kind == "U":
                node = Until(node, right)
            else:
                node = Release(node, right)

    def unary(self) -> Formula:
        prefix: list[Callable[[Formula], Formula]] = []
        while self.kind() in _UNARY:
            token = self.advance()
            self.enter(token)
            prefix.append(_UNARY[_NORMALISE.get(token.kind, token.kind)])
        node = self.primary()
        for operator in reversed(prefix):
            node = operator(node)
        self.depth -= len(prefix)
        return node

    def primary(self) -> Formula:
        token = self.peek()
        if token.kind == "true":
            self.advance()
            return TRUE
        if token.kind == "false":
            self.advance()
            return FALSE
        if token.kind == "(":
            self.advance()
            if self.peek().kind == "end":
                raise self.fail("a formula after '('")
            self.enter(token)
            node = self.expression(0)
            self.expect(")", "')' to close the parenthesis opened at column " + str(token.column))
            self.depth -= 1
            return node
        if token.kind == "ident":
            self.advance()
            if self.peek().kind == "(":
                return self.action(token)
            return Atom(token.text)
        raise self.fail("an atom, 'true', 'false', a unary operator (! X F G) or '('")

    def action(self, name: Token) -> Formula:
        arity = ACTION_ARITY.get(name.text)
        if arity is None:
            known = ", ".join(f"{key}/{value}" for key, value in ACTION_ARITY.items())
            raise LTLSyntaxError(
                f"unknown action predicate {name.text!r}; the action predicates are {known} "
                "(an identifier followed by '(' must be one of them)",
                self.text,
                name.column,
            )
        self.advance()  # "("
        args: list[str] = []
        for index in range(arity):
            if index:
                self.expect(",", f"',' and the next argument of {name.text} ({arity} arguments)")
            what = "an object name" if index == 0 else "a region name"
            arg = self.peek()
            if arg.kind != "ident":
                raise self.fail(f"{what} as argument {index + 1} of {name.text}")
            args.append(self.advance().text)
        self.expect(")", f"')' after the {arity} argument(s) of {name.text}")
        return Atom(f"{name.text}({', '.join(args)})")


def parse_ltl(text: str) -> Formula:
    """Parse an LTL formula (docs/concepts/symbolic-controller.md#task-syntax syntax) into its frozen syntax tree.

    Raises :class:`rip_opt.errors.LTLSyntaxError` (with the column and what was expected) on bad
    input, including input that is not a string, and on formulas beyond the documented limits
    (:data:`MAX_FORMULA_DEPTH`, :data:`MAX_FORMULA_SIZE`, :data:`MAX_FORMULA_TEXT`).

    Parameters
    ----------
    text : str
        The formula.

    Returns
    -------
    Formula
        The syntax tree.

    Raises
    ------
    LTLSyntaxError
        On bad input, with the column and what was expected.
    """
    if not isinstance(text, str):
        raise LTLSyntaxError(f"an LTL formula must be a string, got {type(text).__name__}", repr(text), 1)
    if len(text) > MAX_FORMULA_TEXT:
        raise _limit_error(
            f"the formula text is {len(text)} characters long, more than {MAX_FORMULA_TEXT}; "
            "split the task into smaller ones",
            text,
            1,
        )
    try:
        return _Parser(text).parse()
    except RecursionError:  # not expected within the limits; kept as a last guard
        raise LTLSyntaxError("the formula is nested too deeply to parse; simplify or split it", text, 1) from None


def _check_expansion(node: Formula, text: str) -> None:
    size = expanded_size(node)
    if size > MAX_EXPANDED_SIZE:
        raise _limit_error(
            f"the formula grows to about {size} operators once -> and <-> are expanded, more than "
            f"{MAX_EXPANDED_SIZE} (each <-> copies both of its sides); nest fewer <->, e.g. state the "
            "cases separately",
            text,
            max(1, text.find("<->") + 1),
        )


def check_formula_limits(node: Formula) -> None:
    """Refuse a parsed formula beyond :data:`MAX_FORMULA_SIZE` nodes or :data:`MAX_FORMULA_DEPTH` height.

    For formulas built in code rather than parsed; walks the tree without recursion.  Raises
    :class:`rip_opt.errors.LTLSyntaxError` saying which limit was passed.
    """
    size = 0
    height = 0
    stack: list[tuple[Formula, int]] = [(node, 0)]
    while stack:
        current, level = stack.pop()
        size += 1
        height = max(height, level)
        if size > MAX_FORMULA_SIZE or height > MAX_FORMULA_DEPTH:
            break
        stack.extend((kid, level + 1) for kid in current.children())
    if size > MAX_FORMULA_SIZE:
        raise LTLSyntaxError(
            f"the formula has more than {MAX_FORMULA_SIZE} atoms and operators; split the task into smaller ones",
            f"<formula of more than {MAX_FORMULA_SIZE} nodes>",
            1,
        )
    if height > MAX_FORMULA_DEPTH:
        raise LTLSyntaxError(
            f"the formula nests deeper than {MAX_FORMULA_DEPTH} levels; write it with less nesting, "
            "e.g. split the task into conjuncts",
            f"<formula nested more than {MAX_FORMULA_DEPTH} deep>",
            1,
        )
    _check_expansion(node, "<formula built in code>")
