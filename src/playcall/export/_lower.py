"""The rewrites into the smaller fragments export targets speak that need the spec's
variables (the general rewrites, which do not, are :mod:`playcall.ltl.rewrite`):
comparisons enumerated into the values that satisfy them, enum values as comparisons or
indices, the literals of each encoding; and the partial evaluation LTLMoP uses to drop an
invariant's initial copy. Classification and the shared checks are
:mod:`playcall.export._classify`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import TypeAlias

from playcall.export._classify import ExportError
from playcall.ltl.ast import (
    FALSE,
    TRUE,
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
    conj,
    disj,
    walk,
)
from playcall.ltl.rewrite import Transformer, expand_exactly_one, push_next
from playcall.spec.model import GR1Spec, Variable

__all__ = [
    "MAX_COMPARE_CASES",
    "bits_literal",
    "bool_literal",
    "compare_solutions",
    "enum_value_terms",
    "evaluate_partial",
    "expand_compare",
    "expand_compares",
    "has_arith",
    "int_bool_terms",
    "is_enum_tautology",
    "literal_assignment",
    "lower_enum_values",
    "lowering",
    "value_literal",
]

MAX_COMPARE_CASES = 1 << 16


def is_enum_tautology(spec: GR1Spec, f: Formula) -> bool:
    """Whether ``f`` is ``one(v1, ..., vk)`` (all current or all next) over exactly the
    values of one enum variable: true by construction of the enum encoding."""
    if not isinstance(f, ExactlyOne):
        return False
    names: list[str] = []
    primed: set[bool] = set()
    for a in f.args:
        if isinstance(a, Next) and isinstance(a.arg, Var):
            names.append(a.arg.name)
            primed.add(True)
        elif isinstance(a, Var):
            names.append(a.name)
            primed.add(False)
        else:
            return False
    if len(primed) != 1:
        return False
    found = [spec.enum_value(n) for n in names]
    if any(x is None for x in found):
        return False
    vars_ = {x[0].name for x in found if x is not None}
    if len(vars_) != 1:
        return False
    var = spec.variable(vars_.pop())
    return sorted(names) == sorted(var.values) and len(names) == len(var.values)


# --- integer comparisons by enumeration -----------------------------------------------------

Slot: TypeAlias = tuple[str, bool]  # (variable name, next value?)


def _term_slots(spec: GR1Spec, t: Term, out: list[Slot]) -> None:
    if isinstance(t, IntVar):
        if _term_variable(spec, t.name) is not None and (t.name, t.primed) not in out:
            out.append((t.name, t.primed))
    elif isinstance(t, Arith):
        _term_slots(spec, t.left, out)
        _term_slots(spec, t.right, out)


def _term_variable(spec: GR1Spec, name: str) -> Variable | None:
    for var in spec.variables:
        if var.name == name:
            return var
    return None


def _eval_term(spec: GR1Spec, t: Term, values: dict[Slot, int]) -> int:
    if isinstance(t, IntConst):
        return t.value
    if isinstance(t, IntVar):
        if (t.name, t.primed) in values:
            return values[(t.name, t.primed)]
        found = spec.enum_value(t.name)
        if found is not None:
            return found[1]
        raise ExportError(f"unknown name {t.name!r} in an integer term")
    if isinstance(t, Arith):
        left = _eval_term(spec, t.left, values)
        right = _eval_term(spec, t.right, values)
        return left + right if t.op == "+" else left - right
    raise ExportError(f"unsupported term {t!r}")


def _holds(op: str, a: int, b: int) -> bool:
    return {
        "=": a == b,
        "!=": a != b,
        "<": a < b,
        "<=": a <= b,
        ">": a > b,
        ">=": a >= b,
    }[op]


def compare_solutions(
    spec: GR1Spec, cmp: Compare
) -> tuple[tuple[Slot, ...], list[tuple[int, ...]]]:
    """The variables (with next flags) of a comparison and every combination of their
    values (in their declared domains) that satisfies it -- exact integer arithmetic, as
    the engine's. Raises :class:`ExportError` when there are too many combinations."""
    slots: list[Slot] = []
    _term_slots(spec, cmp.left, slots)
    _term_slots(spec, cmp.right, slots)
    domains: list[range] = []
    total = 1
    for name, _ in slots:
        var = _term_variable(spec, name)
        assert var is not None
        domains.append(range(var.low, var.high + 1))
        total *= var.domain_size
    if total > MAX_COMPARE_CASES:
        raise ExportError(
            f"the comparison ranges over {total} value combinations",
            "the target has no integers; use smaller domains",
            "export-too-large",
        )
    solutions: list[tuple[int, ...]] = []
    for combo in itertools.product(*domains):
        values = dict(zip(slots, combo, strict=True))
        if _holds(cmp.op, _eval_term(spec, cmp.left, values), _eval_term(spec, cmp.right, values)):
            solutions.append(combo)
    return tuple(slots), solutions


class _ExpandCompares(Transformer):
    def __init__(self, spec: GR1Spec, literal: Callable[[Variable, bool, int], Formula]) -> None:
        self.spec = spec
        self.literal = literal

    def compare(self, f: Compare) -> Formula:
        return expand_compare(self.spec, f, self.literal)


def expand_compare(
    spec: GR1Spec, cmp: Compare, literal: Callable[[Variable, bool, int], Formula]
) -> Formula:
    """The disjunction of the value combinations that satisfy ``cmp``, each a conjunction
    of ``literal(variable, next?, value)``."""
    slots, solutions = compare_solutions(spec, cmp)
    if not slots:
        return TRUE if solutions else FALSE
    cases: list[Formula] = []
    for combo in solutions:
        parts: list[Formula] = []
        for (name, primed), value in zip(slots, combo, strict=True):
            var = _term_variable(spec, name)
            assert var is not None
            parts.append(literal(var, primed, value))
        cases.append(conj(parts))
    return disj(cases)


def expand_compares(
    spec: GR1Spec,
    f: Formula,
    literal: Callable[[Variable, bool, int], Formula],
) -> Formula:
    """Replace every comparison by the disjunction of the value combinations that satisfy
    it (:func:`expand_compare`). Call after :func:`~playcall.ltl.rewrite.push_next` (next
    values are primed terms)."""
    return _ExpandCompares(spec, literal).transform(f)


def bool_literal(name: str, primed: bool, value: int) -> Formula:
    """The boolean ``name`` (its next value if ``primed``) equal to ``value`` (0 or 1)."""
    atom: Formula = Next(Var(name)) if primed else Var(name)
    return atom if value else Not(atom)


def value_literal(var: Variable, primed: bool, value: int) -> Formula:
    """``var = value`` as an AST comparison (primed for next values)."""
    return Compare("=", IntVar(var.name, primed), IntConst(value))


def bits_literal(bits: Sequence[str], offset: int, primed: bool) -> Formula:
    """The conjunction fixing ``bits`` (least significant first) to ``offset``."""
    parts: list[Formula] = []
    for k, bit in enumerate(bits):
        atom: Formula = Next(Var(bit)) if primed else Var(bit)
        parts.append(atom if (offset >> k) & 1 else Not(atom))
    return conj(parts)


class _EnumPropositions(Transformer):
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec

    def var(self, f: Var) -> Formula:
        if any(v.name == f.name for v in self.spec.variables):
            return f
        found = self.spec.enum_value(f.name)
        if found is not None:
            var, index = found
            return Compare("=", IntVar(var.name), IntConst(index))
        return f


def lower_enum_values(spec: GR1Spec, f: Formula) -> Formula:
    """Every enum value used as a proposition (``R_BC``) as the comparison
    ``region = index`` (a variable name takes precedence over a value name)."""
    return _EnumPropositions(spec).transform(f)


class _EnumTerms(Transformer):
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec

    def compare(self, f: Compare) -> Formula:
        return Compare(f.op, _const_values(self.spec, f.left), _const_values(self.spec, f.right))


def enum_value_terms(spec: GR1Spec, f: Formula) -> Formula:
    """Enum value names used inside integer terms (``region = R_BC`` written with
    ``IntVar('R_BC')``) as their indices."""
    return _EnumTerms(spec).transform(f)


def lowering(
    spec: GR1Spec, compares: Callable[[Formula], Formula], *, enum_propositions: bool
) -> Callable[[Formula], Formula]:
    """The rewrites into a target's fragment, in the order every target needs them:
    ``one(...)`` expanded; with ``enum_propositions``, enum values used as propositions
    as comparisons (targets with integer variables); enum value names in integer terms as
    indices; next operators on the variables; then ``compares``, the target's own
    treatment of comparisons."""

    def lower(f: Formula) -> Formula:
        f = expand_exactly_one(f)
        if enum_propositions:
            f = lower_enum_values(spec, f)
        f = enum_value_terms(spec, f)
        f = push_next(f)
        return compares(f)

    return lower


def _const_values(spec: GR1Spec, t: Term) -> Term:
    if isinstance(t, IntVar):
        if _term_variable(spec, t.name) is None:
            found = spec.enum_value(t.name)
            if found is not None:
                return IntConst(found[1])
        return t
    if isinstance(t, Arith):
        return Arith(t.op, _const_values(spec, t.left), _const_values(spec, t.right))
    return t


def int_bool_terms(spec: GR1Spec, f: Formula) -> bool:
    """Whether a comparison uses a boolean variable as a 0/1 term."""
    for node in walk(f):
        if isinstance(node, Compare):
            slots: list[Slot] = []
            _term_slots(spec, node.left, slots)
            _term_slots(spec, node.right, slots)
            for name, _ in slots:
                var = _term_variable(spec, name)
                if var is not None and var.kind == "bool":
                    return True
    return False


def has_arith(f: Formula) -> bool:
    for node in walk(f):
        if isinstance(node, Compare) and (
            isinstance(node.left, Arith) or isinstance(node.right, Arith)
        ):
            return True
    return False


# --- partial evaluation (is an initial copy implied by the initial conditions?) -------------


def literal_assignment(spec: GR1Spec, formulas: Sequence[Formula]) -> dict[str, int]:
    """The values the top-level literals of ``formulas`` (conjunctions of ``p``, ``¬p``,
    enum values ``R``) fix: booleans 0/1, enum variables their index."""
    values: dict[str, int] = {}
    for f in formulas:
        parts = f.args if isinstance(f, And) else (f,)
        for p in parts:
            positive = not isinstance(p, Not)
            atom = p.arg if isinstance(p, Not) else p
            if not isinstance(atom, Var):
                continue
            var = _term_variable(spec, atom.name)
            if var is not None and var.kind == "bool":
                values[var.name] = int(positive)
                continue
            found = spec.enum_value(atom.name)
            if found is not None and positive:
                values[found[0].name] = found[1]
    return values


def evaluate_partial(spec: GR1Spec, f: Formula, values: dict[str, int]) -> bool | None:
    """Three-valued evaluation of a state formula: True/False when ``values`` decide it,
    None otherwise."""
    if isinstance(f, Const):
        return f.value
    if isinstance(f, Var):
        var = _term_variable(spec, f.name)
        if var is not None:
            v = values.get(var.name)
            return None if v is None or var.kind != "bool" else bool(v)
        found = spec.enum_value(f.name)
        if found is None:
            return None
        v = values.get(found[0].name)
        return None if v is None else v == found[1]
    if isinstance(f, Not):
        a = evaluate_partial(spec, f.arg, values)
        return None if a is None else not a
    if isinstance(f, And | Or):
        results = [evaluate_partial(spec, a, values) for a in f.args]
        decisive = isinstance(f, Or)
        if decisive in results:
            return decisive
        return None if None in results else not decisive
    if isinstance(f, Implies):
        return evaluate_partial(spec, Or((Not(f.left), f.right)), values)
    if isinstance(f, Iff):
        a = evaluate_partial(spec, f.left, values)
        b = evaluate_partial(spec, f.right, values)
        return None if a is None or b is None else a == b
    if isinstance(f, ExactlyOne):
        results = [evaluate_partial(spec, a, values) for a in f.args]
        if None in results:
            return None
        return results.count(True) == 1
    return None
