"""Recursive-descent parser of the LTL syntax of DESIGN §4.

Grammar (lowest precedence first; ``->`` and the binary temporal operators associate to the right,
``<->``, ``|`` and ``&`` to the left)::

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
"""

from __future__ import annotations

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
)

ACTION_ARITY: dict[str, int] = {"grasp": 1, "release": 2}
"""Action predicates and their number of arguments (object, then region for ``release``)."""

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


class _Parser:
    """Precedence-climbing parser over the token list of one formula."""

    def __init__(self, text: str) -> None:
        self.text = text
        self.tokens = tokenize(text)
        self.pos = 0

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

    def parse(self) -> Formula:
        if self.peek().kind == "end":
            raise self.fail("a formula")
        node = self.iff()
        if self.peek().kind != "end":
            raise self.fail("a binary operator (& | -> <-> U R) or the end of the formula")
        return node

    def iff(self) -> Formula:
        node = self.implies()
        while self.kind() == "<->":
            self.advance()
            node = Iff(node, self.implies())
        return node

    def implies(self) -> Formula:
        node = self.disjunction()
        if self.kind() == "->":
            self.advance()
            return Implies(node, self.implies())
        return node

    def disjunction(self) -> Formula:
        node = self.conjunction()
        while self.kind() == "|":
            self.advance()
            node = Or(node, self.conjunction())
        return node

    def conjunction(self) -> Formula:
        node = self.temporal()
        while self.kind() == "&":
            self.advance()
            node = And(node, self.temporal())
        return node

    def temporal(self) -> Formula:
        node = self.unary()
        kind = self.kind()
        if kind == "U":
            self.advance()
            return Until(node, self.temporal())
        if kind == "R":
            self.advance()
            return Release(node, self.temporal())
        return node

    def unary(self) -> Formula:
        kind = self.kind()
        if kind == "!":
            self.advance()
            return Not(self.unary())
        if kind == "X":
            self.advance()
            return Next(self.unary())
        if kind == "F":
            self.advance()
            return Finally(self.unary())
        if kind == "G":
            self.advance()
            return Globally(self.unary())
        return self.primary()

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
            node = self.iff()
            self.expect(")", "')' to close the parenthesis opened at column " + str(token.column))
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
    """Parse an LTL formula (DESIGN §4 syntax) into its frozen syntax tree.

    Raises :class:`rip_opt.errors.LTLSyntaxError` (with the column and what was expected) on bad
    input, including input that is not a string.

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
    try:
        return _Parser(text).parse()
    except RecursionError:
        raise LTLSyntaxError("the formula is nested too deeply to parse; simplify or split it", text, 1) from None
