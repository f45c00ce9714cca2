"""Export a :class:`GR1Spec` as slugs' ``.structuredslugs`` text.

Read back by :func:`playcall.export.slugs_import.parse_structuredslugs` (and by slugs'
own ``StructuredSlugsParser``). The mapping:

* Variables: booleans as themselves; integers as ``x:low...high``; an enum variable as the
  integer ``name:0...k-1`` (its value names in a comment), and an enum value used as a
  proposition (``R_BC``) as ``region = 2`` (``region' = 2`` for its next value).
* ``one(a1, ..., an)`` as the disjunction ⋁_i (a_i ∧ ⋀_{j≠i} ¬a_j).
* Invariants (safety bodies without a next value, which hold at every state including
  the initial one) as the body over next values in the owner's TRANS section *and* the
  body in the owner's INIT section -- exactly the engine's reading. (slugs reads an
  unprimed TRANS line as a constraint on the pre-state of each transition, which differs
  where a player has no legal move, see :mod:`playcall.export.slugs_import`.)
* A pre-state formula of an imported spec (:func:`~playcall.export.slugs_import.pre_state`)
  as the unprimed TRANS line it came from, so a slugs file round-trips.
* Style as in the reference benchmark files: every binary operator in brackets, chains
  nested to the left, ``!(...)`` negations, next values as primes on variables.
* Comparisons with a negative constant are rearranged so that every numeral is
  non-negative (slugs has no negative numerals); arithmetic stays exact. A comparison that
  uses a boolean as a 0/1 term is written as the disjunction of its satisfying values.

Names slugs cannot take (keywords ``TRUE FALSE X next F G U W``, characters other than
letters, digits, ``_`` and ``.``) are escaped (:mod:`playcall.export.names`).
"""

from __future__ import annotations

import re

from playcall.export._lower import (
    Item,
    check_slugs_rules,
    classify,
    enum_value_terms,
    expand_compares,
    expand_exactly_one,
    int_bool_terms,
    lower_enum_values,
    make_next,
    map_children,
    push_next,
    value_literal,
)
from playcall.export._render import Dialect, render
from playcall.export.names import NameScheme, NameTable, header_lines
from playcall.export.slugs_import import RESERVED_NAMES
from playcall.ltl.ast import (
    Arith,
    Compare,
    Formula,
    IntConst,
    IntVar,
    Not,
    Term,
    Var,
    walk,
)
from playcall.ltl.printers import Style
from playcall.spec.model import GR1Spec, Part, Variable

__all__ = ["SCHEME", "SLUGS_STYLE", "to_structuredslugs"]

SCHEME = NameScheme(
    "structuredslugs", re.compile(r"[A-Za-z_.][A-Za-z0-9_.]*"), frozenset(RESERVED_NAMES)
)
SLUGS_STYLE = Style(
    true="TRUE",
    false="FALSE",
    not_="!",
    next_="X ",
    always="",
    eventually="",
    and_=" & ",
    or_=" | ",
    implies=" -> ",
    iff=" <-> ",
    one="",
    eq=" = ",
    ne=" != ",
    lt=" < ",
    le=" <= ",
    gt=" > ",
    ge=" >= ",
)
_SECTION: dict[Part, str] = {
    "env_init": "ENV_INIT",
    "sys_init": "SYS_INIT",
    "env_safety": "ENV_TRANS",
    "sys_safety": "SYS_TRANS",
    "env_liveness": "ENV_LIVENESS",
    "sys_liveness": "SYS_LIVENESS",
}
_INIT_PARTS: tuple[Part, ...] = ("env_init", "sys_init")
_ORDER: tuple[Part, ...] = (
    "env_init",
    "sys_init",
    "env_safety",
    "sys_safety",
    "env_liveness",
    "sys_liveness",
)


def _linear(t: Term, sign: int, coeffs: dict[tuple[str, bool], int]) -> int:
    if isinstance(t, IntConst):
        return sign * t.value
    if isinstance(t, IntVar):
        key = (t.name, t.primed)
        coeffs[key] = coeffs.get(key, 0) + sign
        return 0
    if isinstance(t, Arith):
        right_sign = sign if t.op == "+" else -sign
        return _linear(t.left, sign, coeffs) + _linear(t.right, right_sign, coeffs)
    raise ValueError(f"unknown term {t!r}")


def _sum(parts: list[Term]) -> Term:
    if not parts:
        return IntConst(0)
    out = parts[0]
    for p in parts[1:]:
        out = Arith("+", out, p)
    return out


def _nonnegative(cmp: Compare) -> Compare:
    """``cmp`` with every variable and numeral moved to the side where it is added."""
    coeffs: dict[tuple[str, bool], int] = {}
    const = _linear(cmp.left, 1, coeffs) + _linear(cmp.right, -1, coeffs)
    left: list[Term] = []
    right: list[Term] = []
    for (name, primed), k in coeffs.items():
        side = left if k > 0 else right
        side.extend(IntVar(name, primed) for _ in range(abs(k)))
    if const > 0:
        left.append(IntConst(const))
    elif const < 0:
        right.append(IntConst(-const))
    return Compare(cmp.op, _sum(left), _sum(right))


def _has_negative(cmp: Compare) -> bool:
    def neg_in(t: Term) -> bool:
        if isinstance(t, IntConst):
            return t.value < 0
        if isinstance(t, Arith):
            return neg_in(t.left) or neg_in(t.right)
        return False

    return neg_in(cmp.left) or neg_in(cmp.right)


def _literal(var: Variable, primed: bool, value: int) -> Formula:
    if var.kind == "bool":
        atom = push_next(Var(var.name), primed)
        return atom if value else Not(atom)
    return value_literal(var, primed, value)


def _fix_compares(spec: GR1Spec, f: Formula) -> Formula:
    if isinstance(f, Compare):
        if int_bool_terms(spec, f):
            return _fix_compares(spec, expand_compares(spec, f, _literal))
        if _has_negative(f):
            return _nonnegative(f)
        return f
    if not any(isinstance(n, Compare) for n in walk(f)):
        return f
    return map_children(f, lambda c: _fix_compares(spec, c))


def lower(spec: GR1Spec, f: Formula) -> Formula:
    """A body in slugs' fragment: no ``one(...)``, enum values as comparisons, next
    operators on variables, numerals non-negative."""
    f = expand_exactly_one(f)
    f = lower_enum_values(spec, f)
    f = enum_value_terms(spec, f)
    f = push_next(f)
    return _fix_compares(spec, f)


def dialect(names: NameTable) -> Dialect:
    return Dialect(SLUGS_STYLE, names, lambda n: n + "'", slugs=True)


def _declaration(var: Variable, names: NameTable) -> str:
    name = names(var.name)
    if var.kind == "bool":
        return name
    return f"{name}:{var.low}...{var.high}"


def _comment_for(item: Item) -> str:
    if not item.label or all(p.kind == "imported" for p in item.source.provenance):
        return ""
    return item.label


def to_structuredslugs(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as ``.structuredslugs`` text. ``header``: start with the comment naming
    the playbook and playcall's version, and label formulas with their provenance
    (``header=False`` prints the bare sections, as in the reference benchmark files).
    Raises :class:`~playcall.errors.InputError` for formulas slugs cannot express."""
    items = classify(spec, "structuredslugs")
    check_slugs_rules(spec, items, "structuredslugs", liveness_next_outputs=True)
    names = NameTable(SCHEME, spec.source or spec.name)
    names.add_all(v.name for v in spec.variables)
    d = dialect(names)
    sections: dict[Part, list[str]] = {part: [] for part in _ORDER}
    extra_init: dict[Part, list[str]] = {p: [] for p in _INIT_PARTS}
    for item in items:
        body = lower(spec, item.body)
        target = sections[item.part]
        note = _comment_for(item) if header else ""
        if item.kind == "invariant":
            own: Part = "env_init" if item.owner == "env" else "sys_init"
            nxt = lower(spec, make_next(item.body))
            if note:
                target.append(f"# {note} (invariant: next state here, initial state in INIT)")
                extra_init[own].append(f"# {note} (invariant, initial state)")
            target.append(render(nxt, d))
            extra_init[own].append(render(body, d))
            continue
        if note:
            suffix = " (pre-state constraint)" if item.kind == "pre_state" else ""
            target.append(f"# {note}{suffix}")
        target.append(render(body, d))
    for init_part in _INIT_PARTS:
        sections[init_part].extend(extra_init[init_part])

    out: list[str] = []
    if header:
        out.extend(header_lines(spec, "structuredslugs", "#", names))
        out.append("")
    for title, owner in (("INPUT", "env"), ("OUTPUT", "sys")):
        out.append(f"[{title}]")
        for var in spec.variables:
            if var.owner != owner:
                continue
            out.append(_declaration(var, names))
            if var.kind == "enum" and header:
                values = ", ".join(f"{i} = {v}" for i, v in enumerate(var.values))
                out.append(f"# {names(var.name)}: {values}")
        out.append("")
    for part in _ORDER:
        out.append(f"[{_SECTION[part]}]")
        out.extend(sections[part])
        out.append("")
    return "\n".join(out).rstrip("\n") + "\n"
