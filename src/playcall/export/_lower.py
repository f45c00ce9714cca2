"""What every exporter shares: classifying the spec's formulas, checking that a target can
express them, and rewriting formulas into the smaller fragments targets speak.

Classification (:func:`classify`) follows the GR1Spec conventions of
:mod:`playcall.spec.model` and the game builder (:mod:`playcall.symbolic.game`):

* ``init`` -- a formula of ``env_init`` / ``sys_init``;
* ``transition`` -- a safety body that mentions a next value;
* ``invariant`` -- a safety body without next values: it holds at every state, the
  initial one included, so targets write ◯body as a transition constraint *and* body as
  an initial condition of the same owner;
* ``pre_state`` -- a safety body built by
  :func:`playcall.export.slugs_import.pre_state` (slugs' TRANS line without primes): the
  body constrains the source state of every transition and is exported without the marker;
* ``liveness`` -- a body J of □◇J.

A top-level ``G`` around a safety body and ``G F`` around a liveness body are stripped, as
the game builder does; any other temporal operator cannot be exported.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export.slugs_import import strip_pre_state
from playcall.ltl.ast import (
    FALSE,
    TRUE,
    Always,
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
    atoms,
    conj,
    disj,
    has_next,
    neg,
    walk,
)
from playcall.spec.model import GR1Spec, Part, SpecFormula, Variable

__all__ = [
    "ExportError",
    "Item",
    "ItemKind",
    "classify",
    "compare_solutions",
    "expand_compares",
    "expand_exactly_one",
    "is_enum_tautology",
    "map_children",
    "owner_of",
    "push_next",
    "value_literal",
]

ItemKind: TypeAlias = Literal["init", "transition", "invariant", "pre_state", "liveness"]
MAX_COMPARE_CASES = 1 << 16


class ExportError(Exception):
    """A formula the target cannot express (turned into a Diagnostic at its provenance)."""

    def __init__(self, message: str, fix: str = "", code: str = "export-unsupported") -> None:
        super().__init__(message)
        self.message = message
        self.fix = fix
        self.code = code


@dataclass(frozen=True, slots=True)
class Item:
    """One formula of the spec, classified; ``body`` has no temporal wrapper and no
    pre-state marker."""

    part: Part
    kind: ItemKind
    body: Formula
    source: SpecFormula

    @property
    def owner(self) -> Literal["env", "sys"]:
        return "env" if self.part.startswith("env") else "sys"

    @property
    def label(self) -> str:
        return self.source.label


def location(spec: GR1Spec, sf: SpecFormula, part: str) -> SourceLocation:
    for prov in sf.provenance:
        if prov.location is not None:
            return prov.location
    return SourceLocation(spec.source or spec.name, field=sf.label or part)


def diagnostic(spec: GR1Spec, item: Item, err: ExportError, target: str) -> Diagnostic:
    where = item.label or item.part
    return Diagnostic(
        location(spec, item.source, item.part),
        f"{target} cannot express {where}: {err.message}",
        err.fix,
        err.code,
    )


def _strip(formula: Formula, part: Part) -> Formula:
    if part.endswith("safety") and isinstance(formula, Always):
        return formula.arg
    if (
        part.endswith("liveness")
        and isinstance(formula, Always)
        and isinstance(formula.arg, Eventually)
    ):
        return formula.arg.arg
    return formula


def classify(spec: GR1Spec, target: str) -> list[Item]:
    """Every formula of ``spec`` as an :class:`Item`, in part order. Raises
    :class:`InputError` for formulas outside GR(1) (nested temporal operators, next
    values in initial conditions, nested next operators)."""
    items: list[Item] = []
    problems: list[Diagnostic] = []
    for part, formulas in spec.parts():
        for sf in formulas:
            body = _strip(sf.formula, part)
            kind: ItemKind
            if part.endswith("init"):
                kind = "init"
            elif part.endswith("liveness"):
                kind = "liveness"
            else:
                inner, marked = strip_pre_state(body)
                if marked:
                    body, kind = inner, "pre_state"
                else:
                    kind = "transition" if has_next(body) else "invariant"
            item = Item(part, kind, body, sf)
            try:
                _check_shape(item)
            except ExportError as err:
                problems.append(diagnostic(spec, item, err, target))
                continue
            items.append(item)
    if problems:
        raise InputError(problems)
    return items


def _check_shape(item: Item) -> None:
    for node in walk(item.body):
        if isinstance(node, Always | Eventually):
            raise ExportError(
                "a temporal operator inside a GR(1) body",
                "write safety formulas as G (φ with X) and liveness as G F (φ)",
                "export-not-gr1",
            )
    if item.kind == "init" and has_next(item.body):
        raise ExportError(
            "a next value in an initial condition", "drop the X / primes", "export-not-gr1"
        )
    _check_nested_next(item.body, False)


def _check_nested_next(f: Formula, under: bool) -> None:
    if isinstance(f, Next):
        if under:
            raise ExportError(
                "a next operator inside a next operator",
                "GR(1) relates only the current and the next state",
                "export-not-gr1",
            )
        _check_nested_next(f.arg, True)
        return
    if isinstance(f, Compare):
        if under and any(primed for t in (f.left, f.right) for primed in _primes(t)):
            raise ExportError(
                "a primed variable inside a next operator",
                "write either X(x = 1) or x' = 1",
                "export-not-gr1",
            )
        return
    for child in f.children():
        _check_nested_next(child, under)


def _primes(t: Term) -> Iterator[bool]:
    if isinstance(t, IntVar):
        yield t.primed
    elif isinstance(t, Arith):
        yield from _primes(t.left)
        yield from _primes(t.right)


def owner_of(spec: GR1Spec, name: str) -> Literal["env", "sys"] | None:
    """The owner of a variable or of the enum variable a value name belongs to."""
    for var in spec.variables:
        if var.name == name:
            return var.owner
    found = spec.enum_value(name)
    return found[0].owner if found is not None else None


def check_slugs_rules(
    spec: GR1Spec,
    items: Sequence[Item],
    target: str,
    *,
    liveness_next_outputs: bool = False,
) -> None:
    """The variable-use rules every target shares with slugs (``[ENV_INIT]`` over inputs
    only, environment safety never over next outputs, environment invariants over inputs
    only). Environment liveness over next outputs (a goal on the step, which slugs reads
    and solves) is accepted with ``liveness_next_outputs`` (the slugs targets) and refused
    otherwise. Raises :class:`InputError`."""
    problems: list[Diagnostic] = []
    for item in items:
        try:
            _check_uses(spec, item, liveness_next_outputs)
        except ExportError as err:
            problems.append(diagnostic(spec, item, err, target))
    if problems:
        raise InputError(problems)


def _check_uses(spec: GR1Spec, item: Item, liveness_next_outputs: bool) -> None:
    if item.owner == "sys" or (item.kind == "liveness" and liveness_next_outputs):
        return
    for name, primed in sorted(atoms(item.body)):
        if owner_of(spec, name) != "sys":
            continue
        if item.kind == "init":
            raise ExportError(
                f"the environment's initial condition mentions the output {name!r}",
                "an assumption's initial condition may mention inputs only",
                "export-env-uses-output",
            )
        if item.kind == "invariant":
            raise ExportError(
                f"the assumption has no next operator and mentions the output {name!r}: as "
                "an invariant it would constrain the next output and the initial output",
                "add X to the input side of the assumption, or move it to the guarantees",
                "export-env-uses-output",
            )
        if primed:
            raise ExportError(
                f"the assumption mentions the next value of the output {name!r}",
                "the environment moves before the system; use the current value",
                "export-env-uses-output",
            )


# --- rewriting ----------------------------------------------------------------------------


def expand_exactly_one(f: Formula) -> Formula:
    """``one(a1, ..., an)`` as ⋁_i (a_i ∧ ⋀_{j≠i} ¬a_j), everywhere in ``f``."""
    if isinstance(f, ExactlyOne):
        args = [expand_exactly_one(a) for a in f.args]
        return disj(
            conj([a, *(neg(b) for j, b in enumerate(args) if j != i)]) for i, a in enumerate(args)
        )
    return map_children(f, expand_exactly_one)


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


def map_children(f: Formula, fn: Callable[[Formula], Formula]) -> Formula:
    if isinstance(f, Not):
        return Not(fn(f.arg))
    if isinstance(f, And):
        return And(tuple(fn(a) for a in f.args))
    if isinstance(f, Or):
        return Or(tuple(fn(a) for a in f.args))
    if isinstance(f, Implies):
        return Implies(fn(f.left), fn(f.right))
    if isinstance(f, Iff):
        return Iff(fn(f.left), fn(f.right))
    if isinstance(f, ExactlyOne):
        return ExactlyOne(tuple(fn(a) for a in f.args))
    if isinstance(f, Next):
        return Next(fn(f.arg))
    if isinstance(f, Always):
        return Always(fn(f.arg))
    if isinstance(f, Eventually):
        return Eventually(fn(f.arg))
    return f


def push_next(f: Formula, under: bool = False) -> Formula:
    """Move every next operator down to the variables: afterwards ``Next`` only wraps a
    ``Var`` and next values of integers are primed ``IntVar`` terms. ``Next(true)`` is
    ``true``. (Expand ``one(...)`` first or not: it is pushed into too.)"""
    if isinstance(f, Next):
        return push_next(f.arg, True)
    if isinstance(f, Var):
        return Next(f) if under else f
    if isinstance(f, Const):
        return f
    if isinstance(f, Compare):
        if not under:
            return f
        return Compare(f.op, _prime_term(f.left), _prime_term(f.right))
    return map_children(f, lambda c: push_next(c, under))


def _prime_term(t: Term) -> Term:
    if isinstance(t, IntVar):
        return IntVar(t.name, True)
    if isinstance(t, Arith):
        return Arith(t.op, _prime_term(t.left), _prime_term(t.right))
    return t


def make_next(f: Formula) -> Formula:
    """◯f with the next operator pushed to the variables."""
    return push_next(f, True)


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


def expand_compares(
    spec: GR1Spec,
    f: Formula,
    literal: Callable[[Variable, bool, int], Formula],
) -> Formula:
    """Replace every comparison by the disjunction of the value combinations that satisfy
    it, each a conjunction of ``literal(variable, next?, value)``. Call after
    :func:`push_next` (next values are primed terms)."""
    if isinstance(f, Compare):
        slots, solutions = compare_solutions(spec, f)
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
    return map_children(f, lambda c: expand_compares(spec, c, literal))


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


def bit_width(var: Variable) -> int:
    """slugs' number of bits for an integer range: ``ceil(log2(high - low + 1))``
    (:attr:`Variable.bit_width <playcall.spec.model.Variable.bit_width>`)."""
    return var.bit_width


def lower_enum_values(spec: GR1Spec, f: Formula) -> Formula:
    """Every enum value used as a proposition (``R_BC``) as the comparison
    ``region = index`` (a variable name takes precedence over a value name)."""
    if isinstance(f, Var):
        if any(v.name == f.name for v in spec.variables):
            return f
        found = spec.enum_value(f.name)
        if found is not None:
            var, index = found
            return Compare("=", IntVar(var.name), IntConst(index))
        return f
    return map_children(f, lambda c: lower_enum_values(spec, c))


def enum_value_terms(spec: GR1Spec, f: Formula) -> Formula:
    """Enum value names used inside integer terms (``region = R_BC`` written with
    ``IntVar('R_BC')``) as their indices."""
    if isinstance(f, Compare):
        return Compare(f.op, _const_values(spec, f.left), _const_values(spec, f.right))
    return map_children(f, lambda c: enum_value_terms(spec, c))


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
