"""Team formulas: the LTL syntax of docs/formulas.md over qualified names ``VEHICLE.NAME``.

Vehicle IDs may contain ``-`` and start with a digit (``uav-1``, ``7b``), which the
formula grammar does not allow in a name (``uav-1`` would read as ``uav - 1``). Before
parsing, every qualified name whose vehicle part is not a grammar name has that part
replaced by a placeholder *of the same length* made of name characters, so that every
position the parser reports is still the position in the text as written; the names are
mapped back afterwards (and in error messages). The grammar of the shared parser is not
changed.
"""

from __future__ import annotations

import re
import string
from collections.abc import Iterator
from dataclasses import dataclass

from playcall.errors import SourceLocation
from playcall.ltl.ast import (
    And,
    Arith,
    Compare,
    Const,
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
    names,
)
from playcall.ltl.parser import FormulaSyntaxError, parse
from playcall.ltl.printers import to_ascii

__all__ = ["QUALIFIED", "map_names", "parse_team_formula", "show"]

QUALIFIED = re.compile(
    r"(?<![A-Za-z0-9_.\-])([A-Za-z0-9_](?:[A-Za-z0-9_.\-]*[A-Za-z0-9_])?)\.([A-Za-z_][A-Za-z0-9_]*)"
)
"""A qualified name in formula text: group 1 the vehicle, group 2 the name."""

_GRAMMAR_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*\Z")


@dataclass(frozen=True, slots=True)
class _Masked:
    text: str  # the text with placeholders, same length as the original
    back: dict[str, str]  # placeholder -> vehicle as written


def _candidates(prefix: str) -> Iterator[str]:
    first = prefix.replace("-", "_")
    if first[0].isdigit():
        first = "V" + first[1:]
    yield first
    for letter in string.ascii_letters:
        yield letter + first[1:]
        if len(first) > 1:
            yield first[:-1] + letter


def _mask(text: str) -> _Masked:
    prefixes = [m.group(1) for m in QUALIFIED.finditer(text)]
    taken = set(prefixes)
    chosen: dict[str, str] = {}
    for prefix in prefixes:
        if prefix in chosen or _GRAMMAR_NAME.match(prefix):
            continue
        for candidate in _candidates(prefix):
            if candidate not in taken and _GRAMMAR_NAME.match(candidate):
                chosen[prefix] = candidate
                taken.add(candidate)
                break
    if not chosen:
        return _Masked(text, {})

    def replace(match: re.Match[str]) -> str:
        prefix = match.group(1)
        return chosen.get(prefix, prefix) + "." + match.group(2)

    masked = QUALIFIED.sub(replace, text)
    assert len(masked) == len(text)
    return _Masked(masked, {v: k for k, v in chosen.items()})


def _unmask_name(name: str, back: dict[str, str]) -> str:
    vehicle, sep, rest = name.rpartition(".")
    if sep and vehicle in back:
        return back[vehicle] + "." + rest
    return name


def map_names(formula: Formula, rename: dict[str, str]) -> Formula:
    """``formula`` with every proposition and integer variable renamed by ``rename``
    (names not in it are kept)."""

    def term(node: Term) -> Term:
        if isinstance(node, IntVar):
            return IntVar(rename.get(node.name, node.name), node.primed)
        if isinstance(node, Arith):
            return Arith(node.op, term(node.left), term(node.right))
        assert isinstance(node, IntConst)
        return node

    def walk(node: Formula) -> Formula:
        if isinstance(node, Var):
            new = rename.get(node.name)
            return node if new is None else Var(new)
        if isinstance(node, Const):
            return node
        if isinstance(node, Not):
            return Not(walk(node.arg))
        if isinstance(node, Next):
            return Next(walk(node.arg))
        if isinstance(node, And):
            return And(tuple(walk(a) for a in node.args))
        if isinstance(node, Or):
            return Or(tuple(walk(a) for a in node.args))
        if isinstance(node, ExactlyOne):
            return ExactlyOne(tuple(walk(a) for a in node.args))
        if isinstance(node, Implies):
            return Implies(walk(node.left), walk(node.right))
        if isinstance(node, Iff):
            return Iff(walk(node.left), walk(node.right))
        if isinstance(node, Compare):
            return Compare(node.op, term(node.left), term(node.right))
        # the temporal operators G and F: same shape, one argument
        arg = node.children()[0]
        return type(node)(walk(arg))  # type: ignore[call-arg]

    return walk(formula)


def parse_team_formula(text: str, *, source: str = "<formula>") -> Formula:
    """Parse a team formula: qualified names such as ``uav-1.R_CS`` are propositions.

    Positions of a :class:`~playcall.ltl.parser.FormulaSyntaxError` are in ``text``'s own
    coordinates (line 1, column 1 is its first character); its message names the
    vehicles as written."""
    masked = _mask(text)
    try:
        formula = parse(masked.text, source=source)
    except FormulaSyntaxError as error:
        if not masked.back:
            raise

        def fix(message: str) -> str:
            return QUALIFIED.sub(
                lambda m: masked.back.get(m.group(1), m.group(1)) + "." + m.group(2), message
            )

        location = SourceLocation(source, error.location.line, error.location.column)
        raise FormulaSyntaxError(
            fix(error.message), location, fix(error.token), fix(error.fix)
        ) from None
    if not masked.back:
        return formula
    rename = {n: _unmask_name(n, masked.back) for n in names(formula)}
    return map_names(formula, {k: v for k, v in rename.items() if k != v})


def show(formula: Formula, limit: int = 60) -> str:
    """A formula as ASCII text, cut to ``limit`` characters (for messages)."""
    text = to_ascii(formula)
    return text if len(text) <= limit else text[: limit - 3] + "..."
