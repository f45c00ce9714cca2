"""Export a :class:`GR1Spec` as a Spectra specification (``.spectra``).

Spectra (Maoz and Ringert) is the input language of the Spectra Tools GR(1) synthesizer.
The mapping:

* ``module <name>``; variables ``env boolean x;`` / ``sys boolean y;``, integers
  ``sys Int(low..high) x;`` and enum variables with their own values
  ``sys {R_o, R_CS, R_BC, R_F} region;`` -- an enum value used as a proposition (``R_BC``)
  is ``region = R_BC``.
* ``env_init`` / ``sys_init`` as ``asm ini`` / ``gar ini``; safety bodies as ``asm alw`` /
  ``gar alw`` with ``next(...)`` for next values; liveness as ``asm alwEv`` / ``gar
  alwEv``.
* An invariant (a safety body without a next value) is written as it is: Spectra reads
  ``alw φ`` as the LTL formula G φ, which holds at every state including the initial one
  -- the GR1Spec meaning. A pre-state formula of an imported slugs spec is written the
  same way (a comment marks it); the two readings differ only where a player has no legal
  move (see :mod:`playcall.export.slugs_import`).
* ``one(...)`` is expanded; comparisons with arithmetic, negative numerals, booleans as
  0/1 terms or enum variables compared other than with ``=``/``!=`` against a value are
  written as the disjunction of their satisfying values (Spectra's own integer arithmetic
  is not the engine's exact arithmetic).

Names that are Spectra keywords (``module``, ``env``, ``sys``, ``next``, ``alw``, ``G``,
``GF``, ``Int``, ``boolean``, ...) or not identifiers are escaped (:mod:`.names`).
"""

from __future__ import annotations

import re
from collections.abc import Callable

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export._lower import (
    Item,
    check_slugs_rules,
    classify,
    enum_value_terms,
    expand_compares,
    expand_exactly_one,
    has_arith,
    int_bool_terms,
    lower_enum_values,
    map_children,
    push_next,
    value_literal,
)
from playcall.export._render import Dialect, render
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import Compare, Formula, IntConst, IntVar, Not, Var
from playcall.ltl.printers import Style
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "SCHEME", "to_spectra"]

KEYWORDS = words(
    """
    module spec import define weight output out sysvar sys input in envvar env auxvar aux
    type keep false modulo counter monitor ini initially G trans always alw pattern var GF
    alwEv alwaysEventually predicate boolean Int guarantee gar assumption asm GE GEF regtest
    S SINCE T TRIGGERED Y PREV H HISTORICALLY O ONCE next regexp all any prod sum min max
    FALSE TRUE true trig forall exists not implies or xor iff and mod F X U W reset inc dec
    overflow underflow
    """
)
SCHEME = NameScheme("Spectra", re.compile(r"[A-Za-z_][A-Za-z0-9_]*"), KEYWORDS)
SPECTRA_STYLE = Style(
    true="true",
    false="false",
    not_="!",
    next_="next",
    always="alw ",
    eventually="alwEv ",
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


def _variable(spec: GR1Spec, name: str) -> Variable | None:
    return next((v for v in spec.variables if v.name == name), None)


def _literal(var: Variable, primed: bool, value: int) -> Formula:
    if var.kind == "bool":
        atom = push_next(Var(var.name), primed)
        return atom if value else Not(atom)
    return value_literal(var, primed, value)


def _enum_compare(spec: GR1Spec, cmp: Compare) -> tuple[Variable, IntVar, int] | None:
    """``(variable, term, value)`` when ``cmp`` is ``enumvar (=|!=) k``."""
    if cmp.op not in ("=", "!="):
        return None
    for a, b in ((cmp.left, cmp.right), (cmp.right, cmp.left)):
        if isinstance(a, IntVar) and isinstance(b, IntConst):
            var = _variable(spec, a.name)
            if var is not None and var.kind == "enum" and 0 <= b.value < len(var.values):
                return var, a, b.value
    return None


def _printable(spec: GR1Spec, cmp: Compare) -> bool:
    if has_arith(cmp) or int_bool_terms(spec, cmp):
        return False
    for t in (cmp.left, cmp.right):
        if isinstance(t, IntConst) and t.value < 0:
            return False
        if isinstance(t, IntVar):
            var = _variable(spec, t.name)
            if var is not None and var.kind == "enum" and _enum_compare(spec, cmp) is None:
                return False
    return True


def _fix(spec: GR1Spec, f: Formula) -> Formula:
    if isinstance(f, Compare):
        return f if _printable(spec, f) else expand_compares(spec, f, _literal)
    return map_children(f, lambda c: _fix(spec, c))


def lower(spec: GR1Spec, f: Formula) -> Formula:
    f = expand_exactly_one(f)
    f = lower_enum_values(spec, f)
    f = enum_value_terms(spec, f)
    f = push_next(f)
    return _fix(spec, f)


def _dialect(spec: GR1Spec, names: NameTable) -> Dialect:
    def next_var(name: str) -> str:
        return f"next({name})"

    def compare(cmp: Compare) -> str | None:
        found = _enum_compare(spec, cmp)
        if found is None:
            return None
        var, term, value = found
        name = names(var.name)
        lhs = next_var(name) if term.primed else name
        op = " = " if cmp.op == "=" else " != "
        return f"{lhs}{op}{names(var.values[value])}"

    return Dialect(SPECTRA_STYLE, names, next_var, compare=compare)


def _declaration(var: Variable, names: NameTable) -> str:
    owner = "env" if var.owner == "env" else "sys"
    if var.kind == "bool":
        kind = "boolean"
    elif var.kind == "enum":
        kind = "{" + ", ".join(names(v) for v in var.values) + "}"
    else:
        kind = f"Int({var.low}..{var.high})"
    return f"{owner} {kind} {names(var.name)};"


_KEYWORD: dict[str, str] = {
    "init": "ini",
    "transition": "alw",
    "invariant": "alw",
    "pre_state": "alw",
    "liveness": "alwEv",
}


def _check_ranges(spec: GR1Spec) -> None:
    bad = [v for v in spec.variables if v.kind == "int" and v.low < 0]
    if bad:
        raise InputError(
            [
                Diagnostic(
                    SourceLocation(spec.source or spec.name, field=v.name),
                    f"Spectra integer ranges start at 0; {v.name} is {v.low}...{v.high}",
                    "shift the variable's range to start at 0",
                    "export-unsupported",
                )
                for v in bad
            ]
        )


def to_spectra(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as Spectra text. Raises :class:`~playcall.errors.InputError` for formulas
    Spectra cannot express."""
    items = classify(spec, "Spectra")
    check_slugs_rules(spec, items, "Spectra")
    _check_ranges(spec)
    names = NameTable(SCHEME, spec.source or spec.name)
    for var in spec.variables:
        names.add(var.name)
        names.add_all(var.values)
    module = names.add(spec.name or "spec")
    d = _dialect(spec, names)
    out: list[str] = []
    if header:
        out.extend(header_lines(spec, "Spectra", "//", names))
        out.append("")
    out.append(f"module {module}")
    for owner, title in (("env", "inputs"), ("sys", "outputs")):
        chosen = [v for v in spec.variables if v.owner == owner]
        if not chosen:
            continue
        out.append("")
        out.append(f"// {title}")
        for var in chosen:
            line = _declaration(var, names)
            if header and var.description:
                line += f"  // {' '.join(var.description.split())}"
            out.append(line)
    groups: list[tuple[str, Callable[[Item], bool]]] = [
        ("assumptions", lambda i: i.owner == "env"),
        ("guarantees", lambda i: i.owner == "sys"),
    ]
    for title, chosen_item in groups:
        selected = [i for i in items if chosen_item(i)]
        if not selected:
            continue
        out.append("")
        out.append(f"// {title}")
        word = "asm" if title == "assumptions" else "gar"
        for item in selected:
            if header and item.label:
                note = {
                    "invariant": " (invariant: holds in every state, the initial one too)",
                    "pre_state": " (slugs pre-state constraint, read as an invariant)",
                }.get(item.kind, "")
                out.append(f"// {item.label}{note}")
            text = render(lower(spec, item.body), d)
            out.append(f"{word} {_KEYWORD[item.kind]} {text};")
    return "\n".join(out) + "\n"
