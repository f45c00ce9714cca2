"""Explicit evaluation of formulas on concrete valuations (the spec's semantics, no BDDs).

Used by the executor (assumption monitoring, fallback outputs), the simulator and the
independent verifier. It shares no code with the symbolic engine: a valuation is a plain
mapping from variable name to int (booleans as 0/1, enumerations as the value's index),
and a proposition that names an enumeration value (``R_BC``) is true when its variable
holds that value.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Mapping

from playcall.ltl.ast import (
    And,
    Arith,
    Compare,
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
from playcall.spec.model import GR1Spec

Valuation = Mapping[str, int]


class EnumTable:
    """Maps enumeration value names (``R_BC``) to ``(variable, index)``."""

    def __init__(self, spec: GR1Spec) -> None:
        self.values: dict[str, tuple[str, int]] = {}
        for var in spec.variables:
            if var.kind == "enum":
                for index, value in enumerate(var.values):
                    self.values[value] = (var.name, index)


def _term(term: Term, current: Valuation, nxt: Valuation | None, primed: bool) -> int:
    if isinstance(term, IntConst):
        return term.value
    if isinstance(term, IntVar):
        source = nxt if (term.primed or primed) else current
        if source is None:
            raise ValueError(f"next value of {term.name} needed but not given")
        return source[term.name]
    assert isinstance(term, Arith)
    left = _term(term.left, current, nxt, primed)
    right = _term(term.right, current, nxt, primed)
    return left + right if term.op == "+" else left - right


def evaluate(
    formula: Formula,
    current: Valuation,
    nxt: Valuation | None = None,
    enums: EnumTable | None = None,
    *,
    primed: bool = False,
) -> bool:
    """Truth of a state or transition formula (no G/F) on ``current`` and ``nxt``."""
    table = enums.values if enums is not None else {}

    def ev(node: Formula, under_next: bool) -> bool:
        if isinstance(node, Const):
            return node.value
        if isinstance(node, Var):
            source = nxt if under_next else current
            if source is None:
                raise ValueError(f"next value of {node.name} needed but not given")
            if node.name in table:
                var, index = table[node.name]
                return source[var] == index
            return bool(source[node.name])
        if isinstance(node, Not):
            return not ev(node.arg, under_next)
        if isinstance(node, And):
            return all(ev(a, under_next) for a in node.args)
        if isinstance(node, Or):
            return any(ev(a, under_next) for a in node.args)
        if isinstance(node, Implies):
            return (not ev(node.left, under_next)) or ev(node.right, under_next)
        if isinstance(node, Iff):
            return ev(node.left, under_next) == ev(node.right, under_next)
        if isinstance(node, ExactlyOne):
            return sum(ev(a, under_next) for a in node.args) == 1
        if isinstance(node, Next):
            if under_next:
                raise ValueError("nested next operators are not a GR(1) formula")
            return ev(node.arg, True)
        if isinstance(node, Compare):
            left = _term(node.left, current, nxt, under_next)
            right = _term(node.right, current, nxt, under_next)
            return {
                "=": left == right,
                "!=": left != right,
                "<": left < right,
                "<=": left <= right,
                ">": left > right,
                ">=": left >= right,
            }[node.op]
        if isinstance(node, Eventually):
            raise ValueError("temporal operators cannot be evaluated on one step")
        raise ValueError(f"cannot evaluate {type(node).__name__} on one step")

    return ev(formula, primed)


def has_next(formula: Formula) -> bool:
    """True if the formula refers to next values (so it is a transition formula)."""
    from playcall.ltl.ast import has_next as ast_has_next

    return ast_has_next(formula)


def holds_safety(
    body: Formula, current: Valuation, nxt: Valuation, enums: EnumTable | None
) -> bool:
    """A stored safety body on a transition. A body without next operators is an
    invariant (see :mod:`playcall.spec.model`): it is checked on the next state."""
    if has_next(body):
        return evaluate(body, current, nxt, enums)
    return evaluate(body, nxt, None, enums)


def in_domain(spec: GR1Spec, valuation: Valuation) -> bool:
    return all(v.low <= valuation[v.name] <= v.high for v in spec.variables)


# --- compiled evaluation -------------------------------------------------------------

Check = Callable[[Valuation, Valuation], bool]
TermFn = Callable[[Valuation, Valuation], int]
_NO_NEXT: dict[str, int] = {}
_COMPARE: dict[str, Callable[[int, int], bool]] = {
    "=": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
}


def compile_formula(formula: Formula, enums: EnumTable | None = None) -> Check:
    """Compile a state/transition formula into a fast closure ``f(current, next) -> bool``.

    Same semantics as :func:`evaluate`; used on hot paths (verification, fallback search).
    """
    table = enums.values if enums is not None else {}

    def term(node: Term, under_next: bool) -> TermFn:
        if isinstance(node, IntConst):
            value = node.value
            return lambda c, n: value
        if isinstance(node, IntVar):
            name = node.name
            if node.primed or under_next:
                return lambda c, n: n[name]
            return lambda c, n: c[name]
        assert isinstance(node, Arith)
        left, right = term(node.left, under_next), term(node.right, under_next)
        if node.op == "+":
            return lambda c, n: left(c, n) + right(c, n)
        return lambda c, n: left(c, n) - right(c, n)

    def build(node: Formula, under_next: bool) -> Check:
        if isinstance(node, Const):
            value = node.value
            return lambda c, n: value
        if isinstance(node, Var):
            name = node.name
            if name in table:
                var, index = table[name]
                if under_next:
                    return lambda c, n: n[var] == index
                return lambda c, n: c[var] == index
            if under_next:
                return lambda c, n: bool(n[name])
            return lambda c, n: bool(c[name])
        if isinstance(node, Not):
            arg = build(node.arg, under_next)
            return lambda c, n: not arg(c, n)
        if isinstance(node, And):
            args = tuple(build(a, under_next) for a in node.args)
            return lambda c, n: all(a(c, n) for a in args)
        if isinstance(node, Or):
            args = tuple(build(a, under_next) for a in node.args)
            return lambda c, n: any(a(c, n) for a in args)
        if isinstance(node, Implies):
            left, right = build(node.left, under_next), build(node.right, under_next)
            return lambda c, n: (not left(c, n)) or right(c, n)
        if isinstance(node, Iff):
            left, right = build(node.left, under_next), build(node.right, under_next)
            return lambda c, n: left(c, n) == right(c, n)
        if isinstance(node, ExactlyOne):
            args = tuple(build(a, under_next) for a in node.args)
            return lambda c, n: sum(1 for a in args if a(c, n)) == 1
        if isinstance(node, Next):
            if under_next:
                raise ValueError("nested next operators are not a GR(1) formula")
            return build(node.arg, True)
        if isinstance(node, Compare):
            lhs, rhs = term(node.left, under_next), term(node.right, under_next)
            compare = _COMPARE[node.op]
            return lambda c, n: compare(lhs(c, n), rhs(c, n))
        raise ValueError(f"cannot evaluate {type(node).__name__} on one step")

    return build(formula, False)


def compile_safety(body: Formula, enums: EnumTable | None = None) -> Check:
    """A stored safety body as a closure over a transition ``(current, next)``; a body
    without next operators is an invariant, checked on the next state."""
    if has_next(body):
        return compile_formula(body, enums)
    inner = compile_formula(body, enums)
    return lambda c, n: inner(n, _NO_NEXT)
