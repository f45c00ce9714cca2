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
from dataclasses import replace

from playcall.export._classify import Item
from playcall.export._lower import (
    bool_literal,
    expand_compare,
    int_bool_terms,
    lowering,
    value_literal,
)
from playcall.export._render import Dialect, render
from playcall.export._slugs import SlugsLayout
from playcall.export.contract import Entry, ExportOptions, Job, Lowering, Printer, export_with
from playcall.export.names import NameScheme, NameTable, header_lines
from playcall.export.slugs_import import RESERVED_NAMES
from playcall.ltl.ast import Arith, Compare, Formula, IntConst, IntVar, Term
from playcall.ltl.printers import ASCII
from playcall.ltl.rewrite import map_compares
from playcall.spec.model import GR1Spec, Variable

__all__ = ["SCHEME", "SLUGS_STYLE", "STRUCTUREDSLUGS", "StructuredSlugs", "to_structuredslugs"]

SCHEME = NameScheme(
    "structuredslugs", re.compile(r"[A-Za-z_.][A-Za-z0-9_.]*"), frozenset(RESERVED_NAMES)
)
# the exporters print ASCII's connectives; slugs spells the constants in capitals
SLUGS_STYLE = replace(ASCII, true="TRUE", false="FALSE", always="", eventually="", one="")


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
        return bool_literal(var.name, primed, value)
    return value_literal(var, primed, value)


def _fix_compare(spec: GR1Spec, cmp: Compare) -> Formula:
    if int_bool_terms(spec, cmp):
        return map_compares(expand_compare(spec, cmp, _literal), lambda c: _fix_compare(spec, c))
    if _has_negative(cmp):
        return _nonnegative(cmp)
    return cmp


def lower(spec: GR1Spec, f: Formula) -> Formula:
    """A body in slugs' fragment: no ``one(...)``, enum values as comparisons, next
    operators on variables, numerals non-negative."""
    return STRUCTUREDSLUGS.lowering(spec)(f)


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


class StructuredSlugs:
    """The ``.structuredslugs`` exporter (:class:`~playcall.export.contract.Exporter`)."""

    name = "structuredslugs"
    suffix = ".structuredslugs"
    target = "structuredslugs"
    liveness_next_outputs = True
    scheme = SCHEME

    def lowering(self, spec: GR1Spec) -> Lowering:
        return lowering(
            spec, lambda f: map_compares(f, lambda c: _fix_compare(spec, c)), enum_propositions=True
        )

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        d = dialect(names)
        return lambda f: render(f, d)

    def sections(self, job: Job) -> _Sections:
        return _Sections(job)


class _Sections:
    def __init__(self, job: Job) -> None:
        self.job = job
        self.layout = SlugsLayout()
        job.names.add_all(v.name for v in job.spec.variables)

    def add(self, entry: Entry) -> None:
        render, layout = self.job.render, self.layout
        target = layout.lines[entry.part]
        note = _comment_for(entry.item) if self.job.options.header else ""
        if entry.step is not None:  # an invariant
            late = layout.late_init[layout.init_part(entry.owner)]
            if note:
                target.append(f"# {note} (invariant: next state here, initial state in INIT)")
                late.append(f"# {note} (invariant, initial state)")
            target.append(render(entry.step))
            late.append(render(entry.body))
            return
        if note:
            suffix = " (pre-state constraint)" if entry.kind == "pre_state" else ""
            target.append(f"# {note}{suffix}")
        target.append(render(entry.body))

    def variable(self, var: Variable) -> None:
        pass

    def text(self) -> str:
        spec, names, header = self.job.spec, self.job.names, self.job.options.header
        declarations: dict[str, list[str]] = {"env": [], "sys": []}
        for var in spec.variables:
            lines = declarations[var.owner]
            lines.append(_declaration(var, names))
            if var.kind == "enum" and header:
                values = ", ".join(f"{i} = {v}" for i, v in enumerate(var.values))
                lines.append(f"# {names(var.name)}: {values}")
        head = header_lines(spec, "structuredslugs", "#", names) if header else []
        return self.layout.text(head, declarations["env"], declarations["sys"])


STRUCTUREDSLUGS = StructuredSlugs()


def to_structuredslugs(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as ``.structuredslugs`` text. ``header``: start with the comment naming
    the playbook and playcall's version, and label formulas with their provenance
    (``header=False`` prints the bare sections, as in the reference benchmark files).
    Raises :class:`~playcall.errors.InputError` for formulas slugs cannot express."""
    return export_with(STRUCTUREDSLUGS, spec, ExportOptions(header=header))
