"""Parse LTL formula text into the :mod:`playcall.ltl.ast` (grammar in ``grammar.lark``).

Syntax (ASCII; the Unicode spellings are accepted too; full reference in
``docs/formulas.md``), loosest binding first::

    a <-> b            also ↔             non-associative
    a -> b             also →             right-associative
    a | b              also || \\/ ∨       n-ary: one Or
    a & b              also && /\\ ∧       n-ary: one And
    !a  X a  G a  F a  also ~ ¬, ◯, [] □, <> ◇; GF a is G F a   (prefix)
    x <= y + 1         = == != < <= > >= ≠ ≤ ≥   non-associative, integer terms
    x + 1, x - 1       left-associative, integer terms only
    a'                 also ′; postfix prime, tightest: a' is X a, !a' is !(X a)

Atoms: ``true``/``false`` (also ``TRUE``/``FALSE``), identifiers
``[A-Za-z_][A-Za-z0-9_.]*`` other than the keywords ``G F X GF true false TRUE FALSE one``,
``one(f, g, ...)`` (exactly one holds) and parenthesised formulas. Integer literals (and
``-3``) are terms, allowed only in comparisons; there an identifier is an ``IntVar`` and
``x'`` a primed ``IntVar``. ``#`` starts a comment to the end of the line.

Only chains of one operator written without parentheses are flattened: ``a & b & c`` is
``And((a, b, c))`` and ``(a & b) & c`` is ``And((And((a, b)), c))``, so parsing and
:func:`playcall.ltl.printers.to_ascii` are exact inverses.
"""

from __future__ import annotations

from importlib import resources
from typing import Final

from lark import Lark, Token, Tree
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from playcall.errors import Diagnostic, PlaycallError, SourceLocation
from playcall.limits import LIMITS_DOC, MAX_FORMULA_DEPTH, MAX_INT_DIGITS
from playcall.ltl.ast import (
    Always,
    And,
    Arith,
    ArithOp,
    Compare,
    CompareOp,
    Const,
    Eventually,
    ExactlyOne,
    Formula,
    Iff,
    Implies,
    IntConst,
    IntVar,
    Next,
    Not,
    Or,
    Term,
    Var,
)

__all__ = ["KEYWORDS", "FormulaSyntaxError", "parse"]

KEYWORDS: Final = frozenset({"G", "F", "X", "GF", "true", "false", "TRUE", "FALSE", "one"})
"""Words that cannot be used as proposition or variable names."""

_GRAMMAR: Final = resources.files("playcall.ltl").joinpath("grammar.lark").read_text("utf-8")
_LARK: Final = Lark(
    _GRAMMAR,
    parser="lalr",
    lexer="contextual",
    propagate_positions=True,
    maybe_placeholders=False,
    cache=True,  # the analysed grammar in the temp directory: ~50 ms less per start
)

_CODE: Final = "formula-syntax"
_DOCS: Final = "see docs/formulas.md"


class FormulaSyntaxError(PlaycallError):
    """A formula does not parse. ``location`` is in the caller's coordinates.

    ``token`` is the offending text ("" at the end of the formula), ``message`` says what
    was expected, ``fix`` how to repair it.
    """

    def __init__(self, message: str, location: SourceLocation, token: str = "", fix: str = ""):
        self.message = message
        self.location = location
        self.token = token
        self.fix = fix
        super().__init__(self.diagnostic.render())

    @property
    def diagnostic(self) -> Diagnostic:
        return Diagnostic(location=self.location, message=self.message, fix=self.fix, code=_CODE)

    def __reduce__(self) -> tuple[type[FormulaSyntaxError], tuple[str, SourceLocation, str, str]]:
        return (type(self), (self.message, self.location, self.token, self.fix))


def parse(text: str, *, source: str = "<formula>", line: int = 1, column: int = 1) -> Formula:
    """Parse ``text`` (the syntax of this module's docstring) into a formula.

    ``line`` and ``column`` (1-based) are where ``text`` starts in ``source``, so errors in
    a formula found inside a YAML file point into the YAML file; on the text's later lines
    the column is the column within ``text`` (the YAML layer adjusts for indentation that
    block scalars strip). Raises
    :class:`FormulaSyntaxError`, never a Lark exception.
    """
    where = _Where(text, source, line, column)
    try:
        tree = _LARK.parse(text)
    except UnexpectedInput as exc:
        raise _syntax_error(exc, where) from None
    except LarkError as exc:  # pragma: no cover - defensive: Lark raises UnexpectedInput
        raise FormulaSyntaxError(str(exc), where.at(1, 1), fix=_DOCS) from None
    (root,) = tree.children
    assert isinstance(root, Tree)
    _check_limits(root, where)
    try:
        return _Builder(where).formula(root)
    except RecursionError:
        raise FormulaSyntaxError(
            "the formula is nested too deeply", where.at(1, 1), fix="split it into parts"
        ) from None


def _check_limits(root: Tree[Token], where: _Where) -> None:
    """Refuse a parse tree deeper than MAX_FORMULA_DEPTH (every later stage recurses over
    formulas) or an integer literal of more than MAX_INT_DIGITS digits (Python refuses to
    convert more than 4300), before anything walks the tree recursively."""
    stack: list[tuple[Tree[Token], int]] = [(root, 1)]
    while stack:
        tree, depth = stack.pop()
        if depth > MAX_FORMULA_DEPTH:
            meta = tree.meta
            raise FormulaSyntaxError(
                f"the formula nests operators more than {MAX_FORMULA_DEPTH} deep, the limit "
                f"({LIMITS_DOC})",
                where.at(getattr(meta, "line", 1), getattr(meta, "column", 1)),
                fix="split it into several formulas, or write long chains without "
                "parentheses (a & b & c is one level, not three)",
            )
        for child in tree.children:
            if isinstance(child, Tree):
                stack.append((child, depth + 1))
            elif child.type == "INT" and len(child) > MAX_INT_DIGITS:
                raise FormulaSyntaxError(
                    f"an integer with {len(child)} digits; playcall reads integers of at "
                    f"most {MAX_INT_DIGITS} digits ({LIMITS_DOC})",
                    where.at(child.line or 1, child.column or 1),
                    str(child)[:20],
                    "write a smaller number",
                )


# --- positions ----------------------------------------------------------------------


class _Where:
    """Maps positions inside ``text`` to the caller's file coordinates."""

    def __init__(self, text: str, source: str, line: int, column: int) -> None:
        self.text = text
        self.source = source
        self.line = line
        self.column = column

    def at(self, line: int, column: int) -> SourceLocation:
        if line <= 1:
            return SourceLocation(self.source, self.line, self.column + column - 1)
        return SourceLocation(self.source, self.line + line - 1, column)


# --- tree to AST --------------------------------------------------------------------

_COMPARE_OPS: Final[dict[str, CompareOp]] = {
    "=": "=",
    "==": "=",
    "!=": "!=",
    "≠": "!=",
    "<": "<",
    "<=": "<=",
    "≤": "<=",
    ">": ">",
    ">=": ">=",
    "≥": ">=",
}
_ARITH_OPS: Final[dict[str, ArithOp]] = {"+": "+", "-": "-"}
_PREFIX: Final[dict[str, type[Not | Next | Always | Eventually]]] = {
    "not_": Not,
    "next_": Next,
    "always": Always,
    "eventually": Eventually,
}


class _Builder:
    """Turns the untyped parse tree into formulas and terms, checking which is which."""

    def __init__(self, where: _Where) -> None:
        self.where = where

    def _error(self, tree: Tree[Token], message: str, fix: str) -> FormulaSyntaxError:
        meta = tree.meta
        token = self.where.text[meta.start_pos : meta.end_pos]
        return FormulaSyntaxError(
            message.format(token=token), self.where.at(meta.line, meta.column), token, fix
        )

    def _name(self, tree: Tree[Token]) -> str:
        # The contextual lexer reads a keyword as NAME where the keyword cannot occur
        # (``x = G``); keywords are never names.
        name = str(tree.children[0])
        if name in KEYWORDS:
            raise self._error(
                tree,
                "'{token}' is a keyword and cannot be used as a name here",
                f"rename the variable (reserved words: {', '.join(sorted(KEYWORDS))})",
            )
        return name

    def formula(self, tree: Tree[Token]) -> Formula:
        kind = tree.data
        kids: list[Tree[Token]] = [c for c in tree.children if isinstance(c, Tree)]
        if kind == "name":
            return Var(self._name(tree))
        if kind == "true":
            return Const(True)
        if kind == "false":
            return Const(False)
        if kind in _PREFIX:
            return _PREFIX[kind](self.formula(kids[0]))
        if kind == "prime":
            return Next(self.formula(kids[0]))
        if kind == "always_eventually":
            return Always(Eventually(self.formula(kids[0])))
        if kind == "and_":
            return And(tuple(self.formula(k) for k in kids))
        if kind == "or_":
            return Or(tuple(self.formula(k) for k in kids))
        if kind == "implies":
            return Implies(self.formula(kids[0]), self.formula(kids[1]))
        if kind == "iff":
            return Iff(self.formula(kids[0]), self.formula(kids[1]))
        if kind == "one":
            return ExactlyOne(tuple(self.formula(k) for k in kids))
        if kind == "compare":
            op = _COMPARE_OPS[str(kids[1].children[0])]
            return Compare(op, self.term(kids[0]), self.term(kids[2]))
        if kind in ("int_", "neg_int", "arith"):
            raise self._error(
                tree,
                "'{token}' is an integer term, not a formula",
                "compare it with something (for example 'x = 3'), or write true or false",
            )
        raise AssertionError(f"unknown parse tree node {kind!r}")  # pragma: no cover

    def term(self, tree: Tree[Token]) -> Term:
        kind = tree.data
        if kind == "name":
            return IntVar(self._name(tree))
        if kind == "int_":
            return IntConst(int(str(tree.children[0])))
        if kind == "neg_int":
            return IntConst(-int(str(tree.children[-1])))
        if kind == "arith":
            left, op, right = tree.children
            assert isinstance(left, Tree) and isinstance(right, Tree)
            return Arith(_ARITH_OPS[str(op)], self.term(left), self.term(right))
        if kind == "prime":
            (inner,) = tree.children
            if isinstance(inner, Tree) and inner.data == "name":
                return IntVar(self._name(inner), primed=True)
            raise self._error(
                tree,
                "only a variable can be primed inside a comparison, not '{token}'",
                "prime each variable instead, for example x' + 1 rather than (x + 1)'",
            )
        if kind in ("next_", "always", "eventually", "always_eventually"):
            raise self._error(
                tree,
                "a comparison needs integer terms on both sides, but '{token}' is a temporal "
                "formula",
                "write the next value of an integer variable as x', e.g. x' = x + 1; "
                "to apply X/G/F to the comparison, put it in parentheses: X (x = 3)",
            )
        if kind in ("true", "false"):
            raise self._error(
                tree,
                "'{token}' is a formula, not an integer term",
                "inside a comparison write the numbers 1 and 0 instead of true and false",
            )
        raise self._error(
            tree,
            "a comparison needs integer terms on both sides, but '{token}' is a formula",
            "compare variables, numbers and sums ('x <= y + 1'); "
            "use <-> to say two propositions are equal",
        )


# --- syntax errors ------------------------------------------------------------------

_SHOW: Final[dict[str, str]] = {
    "NAME": "a proposition",
    "INT": "a number",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "_AND": "'&'",
    "_OR": "'|'",
    "_IMP": "'->'",
    "_IFF": "'<->'",
    "_PRIME": '"\'"',
    "EQ": "'='",
    "NE": "'!='",
    "LT": "'<'",
    "LE": "'<='",
    "GT": "'>'",
    "GE": "'>='",
    "PLUS": "'+'",
    "MINUS": "'-'",
    "$END": "the end of the formula",
}
_OPERAND_START: Final = frozenset(
    {"NAME", "INT", "MINUS", "LPAR", "_NOT", "_CIRCLE", "_BOX", "_DIAMOND", "_KW_ONE"}
    | {"_KW_X", "_KW_G", "_KW_F", "_KW_GF", "_KW_TRUE", "_KW_FALSE"}
)
_BINARY: Final = frozenset({"_AND", "_OR", "_IMP", "_IFF"})
_COMPARE: Final = frozenset({"EQ", "NE", "LT", "LE", "GT", "GE"})
_TERM_OPS: Final = _COMPARE | {"PLUS", "MINUS"}
_PREFIX_WORDS: Final = {
    "_NOT": "negation",
    "_KW_X": "next",
    "_CIRCLE": "next",
    "_KW_G": "always",
    "_BOX": "always",
    "_KW_F": "eventually",
    "_DIAMOND": "eventually",
    "_KW_GF": "always-eventually",
}
_XOR_FIX: Final = (
    "there is no xor (a chain of xor is parity, not 'exactly one'); write one(a, b, c) for "
    "exactly one of them, or !(a <-> b) for 'a differs from b'"
)


def _tokens_before(text: str, pos: int | None) -> list[Token]:
    """The tokens of ``text`` that start before ``pos`` (all of them for ``None``)."""
    found: list[Token] = []
    try:
        for token in _LARK.lex(text):
            if pos is not None and token.start_pos is not None and token.start_pos >= pos:
                break
            found.append(token)
    except LarkError:
        pass
    return found


def _open_parens(tokens: list[Token]) -> list[Token]:
    stack: list[Token] = []
    for token in tokens:
        if token.type == "LPAR":
            stack.append(token)
        elif token.type == "RPAR" and stack:
            stack.pop()
    return stack


def _syntax_error(exc: UnexpectedInput, where: _Where) -> FormulaSyntaxError:
    if isinstance(exc, UnexpectedCharacters):
        return _bad_character(exc, where)
    assert isinstance(exc, UnexpectedToken)
    token: Token = exc.token
    at_end = token.type == "$END"
    before = _tokens_before(where.text, None if at_end else token.start_pos)
    prev = before[-1] if before else None
    expected = set(exc.expected)
    if at_end:
        if prev is None:
            location = where.at(1, 1)
        else:
            location = where.at(prev.end_line or 1, prev.end_column or 1)
        found = ""
    else:
        location = where.at(token.line or 1, token.column or 1)
        found = str(token)
    after = f" after '{prev}'" if prev is not None else ""
    seen = f"found '{found}'" if found else "but the formula ends there"

    def error(message: str, fix: str) -> FormulaSyntaxError:
        return FormulaSyntaxError(message, location, found, fix)

    if prev is None and at_end:
        return error("the formula is empty", "write a formula, for example 'G (a -> F b)'")

    if expected & _OPERAND_START and not expected & (_BINARY | {"RPAR", "$END"}):
        # An operand is missing.
        if prev is not None and prev.type in _TERM_OPS:
            what = "a number, an integer variable or '('"
        else:
            what = "a proposition or '('"
        if prev is None:
            message = f"expected a formula, {seen}"
        else:
            message = f"expected {what}{after}, {seen}"
        if prev is not None and prev.type == "_KW_ONE":
            return error(f"expected '(' after 'one', {seen}", "'one' is reserved: one(a, b, c)")
        if prev is not None and prev.type in _PREFIX_WORDS:
            fix = f"'{prev}' ({_PREFIX_WORDS[prev.type]}) needs a formula to apply to"
            if prev.type.startswith("_KW_"):
                fix += (
                    f"; '{prev}' is a keyword, so it cannot be a name "
                    f"(reserved: {', '.join(sorted(KEYWORDS))})"
                )
        elif prev is not None and prev.type == "EQ" and found == ">":
            fix = "write '->' for implication and '<->' for equivalence"
        elif prev is not None and prev.type == "LE" and found == ">":
            fix = "write '<->' for equivalence"
        elif found == ")" and prev is not None and prev.type == "LPAR":
            fix = "put a formula between the parentheses, or remove them"
        elif prev is not None:
            fix = f"write the missing operand{after}, or remove '{prev}'"
        else:
            fix = "start with a proposition, true/false, '(' or a prefix operator (! X G F)"
        return error(message, fix)

    # An operand is complete and something other than an operator follows.
    if at_end and "RPAR" in expected:
        opened = _open_parens(before)
        if opened:
            lpar = opened[-1]
            return error(
                f"missing ')' to close the '(' at {where.at(lpar.line or 1, lpar.column or 1)}",
                "add the ')'",
            )
    if token.type == "RPAR" and not _open_parens(before):
        return error("unmatched ')'", "remove it or add the matching '('")
    if token.type == "NAME" and found.lower() == "xor":
        return error("'xor' is not an operator", _XOR_FIX)
    if token.type == "_IFF" and "_IFF" not in expected:
        return error(
            "'<->' does not chain",
            "add parentheses, e.g. '(a <-> b) <-> c'; for 'exactly one' use one(a, b, c)",
        )
    if token.type in _COMPARE and not expected & _COMPARE:
        return error(
            f"comparisons do not chain: unexpected '{found}'",
            "compare two terms at a time and join them: 'a < b & b < c'",
        )
    if token.type == "COMMA":
        return error("',' outside one(...)", "write one(a, b, c), or join with '&' or '|'")
    if token.type == "_PRIME":
        return error(f"unexpected prime{after}", "prime a proposition or a parenthesised formula")
    if token.type in _OPERAND_START or token.type in _PREFIX_WORDS:
        message = f"expected an operator between '{prev}' and '{found}'"
        return error(message, "join them with '&', '|', '->' or '<->'")
    names = sorted(_SHOW.get(name, name) for name in expected if name in _SHOW)
    return error(
        f"unexpected '{found}'{after}" if found else f"unexpected end of formula{after}",
        f"expected {', '.join(names)}" if names else _DOCS,
    )


def _bad_character(exc: UnexpectedCharacters, where: _Where) -> FormulaSyntaxError:
    char = str(exc.char)
    location = where.at(exc.line or 1, exc.column or 1)
    if char in "^⊻":
        return FormulaSyntaxError(f"'{char}' (xor) is not an operator", location, char, _XOR_FIX)
    if char == "[":
        fix = "write always as '[]' (no space inside) or 'G'"
    else:
        fix = (
            "names use letters, digits, '_' and '.'; the operators are "
            "! & | -> <-> X G F and comparisons (" + _DOCS + ")"
        )
    return FormulaSyntaxError(f"unexpected character '{char}'", location, char, fix)
