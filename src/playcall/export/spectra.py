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
from dataclasses import replace

from playcall.errors import Diagnostic, InputError, SourceLocation
from playcall.export._lower import (
    bool_literal,
    expand_compare,
    has_arith,
    int_bool_terms,
    lowering,
    value_literal,
)
from playcall.export._render import Dialect, render
from playcall.export.contract import Entry, ExportOptions, Job, Lowering, Printer, export_with
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import Compare, Formula, IntConst, IntVar
from playcall.ltl.printers import ASCII
from playcall.ltl.rewrite import map_compares
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "SCHEME", "SPECTRA", "Spectra", "to_spectra"]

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
SPECTRA_STYLE = replace(ASCII, next_="next", always="alw ", eventually="alwEv ", one="")


def _variable(spec: GR1Spec, name: str) -> Variable | None:
    return next((v for v in spec.variables if v.name == name), None)


def _literal(var: Variable, primed: bool, value: int) -> Formula:
    if var.kind == "bool":
        return bool_literal(var.name, primed, value)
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


def _fix(spec: GR1Spec, cmp: Compare) -> Formula:
    return cmp if _printable(spec, cmp) else expand_compare(spec, cmp, _literal)


def lower(spec: GR1Spec, f: Formula) -> Formula:
    return SPECTRA.lowering(spec)(f)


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


_NOTE: dict[str, str] = {
    "invariant": " (invariant: holds in every state, the initial one too)",
    "pre_state": " (slugs pre-state constraint, read as an invariant)",
}


class Spectra:
    """The Spectra exporter (:class:`~playcall.export.contract.Exporter`)."""

    name = "spectra"
    suffix = ".spectra"
    target = "Spectra"
    liveness_next_outputs = False
    scheme = SCHEME

    def lowering(self, spec: GR1Spec) -> Lowering:
        return lowering(
            spec, lambda f: map_compares(f, lambda c: _fix(spec, c)), enum_propositions=True
        )

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        d = _dialect(spec, names)
        return lambda f: render(f, d)

    def sections(self, job: Job) -> _Sections:
        return _Sections(job)


class _Sections:
    def __init__(self, job: Job) -> None:
        _check_ranges(job.spec)
        self.job = job
        for var in job.spec.variables:
            job.names.add(var.name)
            job.names.add_all(var.values)
        self.module = job.names.add(job.spec.name or "spec")
        self.lines: dict[str, list[str]] = {"env": [], "sys": []}

    def add(self, entry: Entry) -> None:
        out = self.lines[entry.owner]
        if self.job.options.header and entry.label:
            out.append(f"// {entry.label}{_NOTE.get(entry.kind, '')}")
        word = "asm" if entry.owner == "env" else "gar"
        out.append(f"{word} {_KEYWORD[entry.kind]} {self.job.render(entry.body)};")

    def variable(self, var: Variable) -> None:
        pass

    def text(self) -> str:
        spec, names, header = self.job.spec, self.job.names, self.job.options.header
        out: list[str] = []
        if header:
            out.extend(header_lines(spec, "Spectra", "//", names))
            out.append("")
        out.append(f"module {self.module}")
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
        for owner, title in (("env", "assumptions"), ("sys", "guarantees")):
            if self.lines[owner]:
                out.append("")
                out.append(f"// {title}")
                out.extend(self.lines[owner])
        return "\n".join(out) + "\n"


SPECTRA = Spectra()


def to_spectra(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as Spectra text. Raises :class:`~playcall.errors.InputError` for formulas
    Spectra cannot express."""
    return export_with(SPECTRA, spec, ExportOptions(header=header))
