"""Immutable abstract syntax of the LTL fragment playcall speaks.

The fragment is what GR(1) specifications need (Piterman, Pnueli and Sa'ar 2006):
propositional connectives, the next operator, the temporal operators "always" (G, □) and
"eventually" (F, ◇), and comparisons over bounded integer terms (``reg = 3``,
``x' <= x + 1``). Every node is a frozen dataclass, so formulas hash, compare structurally
and can be shared freely between stages.

Conventions
-----------
* ``Var(name)`` is a proposition (a boolean variable, or an enumeration value such as a
  region name, which the symbolic layer maps to ``region = k``) or, inside a
  ``Compare``, an integer variable.
* ``Next(arg)`` is ``X arg`` / ``◯ arg`` / ``arg'``.
* ``And`` and ``Or`` are n-ary with at least two arguments (use :func:`conj` and
  :func:`disj` to build them; they flatten and handle the 0- and 1-argument cases).
* ``ExactlyOne(args)`` holds when exactly one argument holds. It states "exactly one
  region" (docs/semantics.md, fix 1: the paper's ⊻ chain is parity, not exclusivity).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from typing import Literal, TypeAlias

CompareOp: TypeAlias = Literal["=", "!=", "<", "<=", ">", ">="]
ArithOp: TypeAlias = Literal["+", "-"]


class Formula:
    """Base class of all formula nodes."""

    __slots__ = ()

    def children(self) -> tuple[Formula, ...]:
        return ()


@dataclass(frozen=True, slots=True)
class Const(Formula):
    value: bool


@dataclass(frozen=True, slots=True)
class Var(Formula):
    name: str


@dataclass(frozen=True, slots=True)
class Not(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)


@dataclass(frozen=True, slots=True)
class And(Formula):
    args: tuple[Formula, ...]

    def __post_init__(self) -> None:
        assert len(self.args) >= 2, "And needs two or more arguments; use conj()"

    def children(self) -> tuple[Formula, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class Or(Formula):
    args: tuple[Formula, ...]

    def __post_init__(self) -> None:
        assert len(self.args) >= 2, "Or needs two or more arguments; use disj()"

    def children(self) -> tuple[Formula, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class Implies(Formula):
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True, slots=True)
class Iff(Formula):
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True, slots=True)
class ExactlyOne(Formula):
    args: tuple[Formula, ...]

    def __post_init__(self) -> None:
        assert len(self.args) >= 1

    def children(self) -> tuple[Formula, ...]:
        return self.args


@dataclass(frozen=True, slots=True)
class Next(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)


@dataclass(frozen=True, slots=True)
class Always(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)


@dataclass(frozen=True, slots=True)
class Eventually(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)


# --- integer terms (only inside Compare) -------------------------------------------


class Term:
    """Base class of integer terms."""

    __slots__ = ()


@dataclass(frozen=True, slots=True)
class IntConst(Term):
    value: int


@dataclass(frozen=True, slots=True)
class IntVar(Term):
    name: str
    primed: bool = False


@dataclass(frozen=True, slots=True)
class Arith(Term):
    op: ArithOp
    left: Term
    right: Term


@dataclass(frozen=True, slots=True)
class Compare(Formula):
    op: CompareOp
    left: Term
    right: Term


# --- constructors -----------------------------------------------------------------

TRUE = Const(True)
FALSE = Const(False)


def conj(parts: Iterable[Formula]) -> Formula:
    """n-ary conjunction, flattened; ``true`` for no parts."""
    flat: list[Formula] = []
    for part in parts:
        if isinstance(part, And):
            flat.extend(part.args)
        elif part != TRUE:
            flat.append(part)
    if not flat:
        return TRUE
    if len(flat) == 1:
        return flat[0]
    return And(tuple(flat))


def disj(parts: Iterable[Formula]) -> Formula:
    """n-ary disjunction, flattened; ``false`` for no parts."""
    flat: list[Formula] = []
    for part in parts:
        if isinstance(part, Or):
            flat.extend(part.args)
        elif part != FALSE:
            flat.append(part)
    if not flat:
        return FALSE
    if len(flat) == 1:
        return flat[0]
    return Or(tuple(flat))


def neg(arg: Formula) -> Formula:
    """Negation that removes a double negation and folds constants."""
    if isinstance(arg, Not):
        return arg.arg
    if isinstance(arg, Const):
        return Const(not arg.value)
    return Not(arg)


def nxt(arg: Formula) -> Formula:
    return Next(arg)


# --- queries ----------------------------------------------------------------------


def walk(formula: Formula) -> Iterator[Formula]:
    """All nodes, pre-order."""
    stack = [formula]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(node.children()))


def _term_names(term: Term, primed: bool) -> Iterator[tuple[str, bool]]:
    if isinstance(term, IntVar):
        yield term.name, term.primed or primed
    elif isinstance(term, Arith):
        yield from _term_names(term.left, primed)
        yield from _term_names(term.right, primed)


def atoms(formula: Formula) -> frozenset[tuple[str, bool]]:
    """The variables a formula mentions, each as ``(name, under_next)``."""
    found: set[tuple[str, bool]] = set()

    def visit(node: Formula, primed: bool) -> None:
        if isinstance(node, Var):
            found.add((node.name, primed))
        elif isinstance(node, Next):
            visit(node.arg, True)
        elif isinstance(node, Compare):
            found.update(_term_names(node.left, primed))
            found.update(_term_names(node.right, primed))
        else:
            for child in node.children():
                visit(child, primed)

    visit(formula, False)
    return frozenset(found)


def names(formula: Formula) -> frozenset[str]:
    """The variable names a formula mentions (current or next)."""
    return frozenset(name for name, _ in atoms(formula))


def temporal_depth(formula: Formula) -> int:
    """Nesting depth of G/F (not X)."""
    if isinstance(formula, Always | Eventually):
        return 1 + temporal_depth(formula.arg)
    return max((temporal_depth(c) for c in formula.children()), default=0)


def _term_primed(term: Term) -> bool:
    if isinstance(term, IntVar):
        return term.primed
    if isinstance(term, Arith):
        return _term_primed(term.left) or _term_primed(term.right)
    return False


def has_next(formula: Formula) -> bool:
    """Whether the formula mentions a next value: an ``X`` or a primed integer variable.
    One walk that stops at the first (the game builder asks this of every formula)."""
    for node in walk(formula):
        if isinstance(node, Next):
            return True
        if isinstance(node, Compare) and (_term_primed(node.left) or _term_primed(node.right)):
            return True
    return False
