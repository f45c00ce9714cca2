"""Print formulas as canonical ASCII, the paper's Unicode notation, or LaTeX.

One renderer (:func:`render`) walks the AST with one precedence table; a :class:`Style`
only supplies the symbols. Binding strength, loosest first (the parser's, see
:mod:`playcall.ltl.parser`)::

    IFF (non-assoc) < IMPLIES (right) < OR (n-ary) < AND (n-ary)
        < PREFIX (! X G F) < COMPARE (non-assoc) < ARITH (+ -, left) < ATOM

Parentheses are added only where the precedence needs them, plus two cases that keep the
AST's exact shape or aid reading:

* an ``And`` directly inside an ``And`` (or ``Or`` in ``Or``) is parenthesised, since the
  parser flattens unparenthesised chains;
* a comparison under a prefix operator is parenthesised: ``G (x = 3)``, not ``G x = 3``.

``to_ascii`` is canonical and is what :func:`playcall.ltl.parser.parse` reads back
exactly; ``to_unicode`` also parses back. ``Next(a)`` prints as ``X a`` / ``◯a``; primes
appear only on integer variables in comparisons (``x' = x + 1``).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum
from typing import Final

from playcall.ltl.ast import (
    Always,
    And,
    Arith,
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

__all__ = [
    "ASCII",
    "LATEX",
    "UNICODE",
    "Prec",
    "Style",
    "latex_name",
    "precedence",
    "render",
    "to_ascii",
    "to_latex",
    "to_unicode",
]


class Prec(IntEnum):
    """Binding strength of a node's top operator; larger binds tighter."""

    IFF = 1
    IMPLIES = 2
    OR = 3
    AND = 4
    PREFIX = 5
    COMPARE = 6
    ARITH = 7
    ATOM = 8


def precedence(node: Formula | Term) -> Prec:
    """The :class:`Prec` of ``node``'s outermost operator."""
    if isinstance(node, Iff):
        return Prec.IFF
    if isinstance(node, Implies):
        return Prec.IMPLIES
    if isinstance(node, Or):
        return Prec.OR
    if isinstance(node, And):
        return Prec.AND
    if isinstance(node, Not | Next | Always | Eventually):
        return Prec.PREFIX
    if isinstance(node, Compare):
        return Prec.COMPARE
    if isinstance(node, Arith):
        return Prec.ARITH
    return Prec.ATOM


def _identity(name: str) -> str:
    return name


_SUBSCRIPTED: Final = re.compile(r"([A-Za-z])_([A-Za-z0-9]+)")


def latex_name(name: str) -> str:
    r"""``R_BC`` -> ``R_{\mathit{BC}}``; other names -> ``\mathit{...}`` with ``\_``."""
    match = _SUBSCRIPTED.fullmatch(name)
    if match:
        return f"{match[1]}_{{\\mathit{{{match[2]}}}}}"
    return "\\mathit{" + name.replace("_", "\\_") + "}"


@dataclass(frozen=True, slots=True)
class Style:
    """The symbols of one notation. Prefix and infix symbols include their spacing."""

    true: str
    false: str
    not_: str
    next_: str
    always: str
    eventually: str
    and_: str
    or_: str
    implies: str
    iff: str
    one: str
    eq: str
    ne: str
    lt: str
    le: str
    gt: str
    ge: str
    plus: str = " + "
    minus: str = " - "
    prime: str = "'"
    comma: str = ", "
    lparen: str = "("
    rparen: str = ")"
    name: Callable[[str], str] = _identity

    def compare_op(self, op: CompareOp) -> str:
        if op == "=":
            return self.eq
        if op == "!=":
            return self.ne
        if op == "<":
            return self.lt
        if op == "<=":
            return self.le
        if op == ">":
            return self.gt
        return self.ge


ASCII: Final = Style(
    true="true",
    false="false",
    not_="!",
    next_="X ",
    always="G ",
    eventually="F ",
    and_=" & ",
    or_=" | ",
    implies=" -> ",
    iff=" <-> ",
    one="one",
    eq=" = ",
    ne=" != ",
    lt=" < ",
    le=" <= ",
    gt=" > ",
    ge=" >= ",
)
UNICODE: Final = Style(
    true="true",
    false="false",
    not_="¬",
    next_="◯",
    always="□",
    eventually="◇",
    and_=" ∧ ",
    or_=" ∨ ",
    implies=" → ",
    iff=" ↔ ",
    one="one",
    eq=" = ",
    ne=" ≠ ",
    lt=" < ",
    le=" ≤ ",
    gt=" > ",
    ge=" ≥ ",
)
LATEX: Final = Style(
    true="\\top",
    false="\\bot",
    not_="\\neg ",
    next_="\\bigcirc ",
    always="\\square ",
    eventually="\\Diamond ",
    and_=" \\wedge ",
    or_=" \\vee ",
    implies=" \\rightarrow ",
    iff=" \\leftrightarrow ",
    one="\\mathrm{one}",
    eq=" = ",
    ne=" \\neq ",
    lt=" < ",
    le=" \\leq ",
    gt=" > ",
    ge=" \\geq ",
    name=latex_name,
)


def render(node: Formula | Term, style: Style) -> str:
    """``node`` in ``style``, with the parentheses the precedence table requires."""

    def sub(child: Formula | Term, parens: bool) -> str:
        text = render(child, style)
        return style.lparen + text + style.rparen if parens else text

    def prefix(symbol: str, arg: Formula) -> str:
        parens = precedence(arg) < Prec.PREFIX or isinstance(arg, Compare)
        return symbol + sub(arg, parens)

    def chain(symbol: str, args: tuple[Formula, ...], prec: Prec) -> str:
        return symbol.join(sub(a, precedence(a) <= prec) for a in args)

    if isinstance(node, Const):
        return style.true if node.value else style.false
    if isinstance(node, Var):
        return style.name(node.name)
    if isinstance(node, Not):
        return prefix(style.not_, node.arg)
    if isinstance(node, Next):
        return prefix(style.next_, node.arg)
    if isinstance(node, Always):
        return prefix(style.always, node.arg)
    if isinstance(node, Eventually):
        return prefix(style.eventually, node.arg)
    if isinstance(node, And):
        return chain(style.and_, node.args, Prec.AND)
    if isinstance(node, Or):
        return chain(style.or_, node.args, Prec.OR)
    if isinstance(node, Implies):  # right-associative
        left = sub(node.left, precedence(node.left) <= Prec.IMPLIES)
        return left + style.implies + sub(node.right, precedence(node.right) < Prec.IMPLIES)
    if isinstance(node, Iff):  # non-associative
        left = sub(node.left, precedence(node.left) <= Prec.IFF)
        return left + style.iff + sub(node.right, precedence(node.right) <= Prec.IFF)
    if isinstance(node, ExactlyOne):
        inner = style.comma.join(render(a, style) for a in node.args)
        return style.one + style.lparen + inner + style.rparen
    if isinstance(node, Compare):  # operands are terms, which always bind tighter
        return render(node.left, style) + style.compare_op(node.op) + render(node.right, style)
    if isinstance(node, IntConst):
        return str(node.value)
    if isinstance(node, IntVar):
        return style.name(node.name) + (style.prime if node.primed else "")
    if isinstance(node, Arith):  # left-associative
        op = style.plus if node.op == "+" else style.minus
        return render(node.left, style) + op + sub(node.right, isinstance(node.right, Arith))
    raise TypeError(f"cannot print {node!r}")


def to_ascii(formula: Formula) -> str:
    """Canonical ASCII (``G F X ! & | -> <-> one(...)``); :func:`parse` reads it back."""
    return render(formula, ASCII)


def to_unicode(formula: Formula) -> str:
    """The paper's notation (``□◇a``, ``◯R_BC``, ``∧ ∨ ¬ → ↔``); also parses back."""
    return render(formula, UNICODE)


def to_latex(formula: Formula) -> str:
    r"""LaTeX math (``\square``, ``\Diamond``, ``\bigcirc``, ``\wedge``, ...)."""
    return render(formula, LATEX)
