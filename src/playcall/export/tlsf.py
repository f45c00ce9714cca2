"""Export a :class:`GR1Spec` in SYNTCOMP's Temporal Logic Synthesis Format (TLSF, basic
fragment, Jacobs, Klein and Schirmer 2016), as read by syfco and the LTL synthesizers of
SYNTCOMP.

TLSF's formula (non-strict Mealy semantics, syfco's ``Writer.Utils.merge``) is

    INITIALLY → (PRESET ∧ ((G REQUIRE ∧ ASSUME) → (G ASSERT ∧ GUARANTEE)))

and the GR(1) spec is written in the standard shape (``strict=False``, the default):
INITIALLY = θe, PRESET = θs, ASSUME = { G ρe; G F Je }, GUARANTEE = { G ρs; G F Js }.

Initial conditions
------------------
θe and θs must *not* be written as plain formulas in ASSUME / GUARANTEE: there they would
be part of the implication, so the system would only have to satisfy θs when the
environment satisfies all of its assumptions forever. In INITIALLY and PRESET they mean
what they mean in GR(1): if the environment starts in θe, the system must start in θs.
The same holds for the initial copy of an invariant (a safety body φ without next values,
which holds at every state including the initial one): φ goes to INITIALLY / PRESET and
G φ to ASSUME / GUARANTEE. A pre-state formula of an imported slugs spec is G φ only.

Strictness
----------
playcall's engine (like slugs and Spectra) decides *strict* realizability: the system
must keep ρs for as long as the environment has kept ρe, not merely when the environment
keeps ρe forever. With ``strict=False`` the two agree unless the system can force the
environment to violate its safety assumption. ``strict=True`` writes ``SEMANTICS:
Mealy,Strict`` with REQUIRE = ρe and ASSERT = ρs, which TLSF defines as ``(ASSERT W
¬REQUIRE)`` -- exactly the GR(1) game; invariants are then ``X φ`` (the next state of a
step the environment made legally) plus φ in PRESET / INITIALLY.

Variables
---------
TLSF signals are booleans. An enum variable is one-hot: one output (or input) per value,
named by the value (``R_BC``), with the domain constraint "exactly one" added like a
range constraint: in PRESET and G in GUARANTEE for a system variable (INITIALLY and
ASSUME for an environment one). An integer variable is binary: bits ``x@k`` (escaped, so
``pc_x_40_0``) of the offset ``x - low``, least significant first, with the unused bit
patterns excluded the same way. Comparisons become the disjunction of their satisfying
values.
"""

from __future__ import annotations

import re

from playcall.export._lower import (
    Item,
    bits_literal,
    check_slugs_rules,
    classify,
    enum_value_terms,
    expand_compares,
    expand_exactly_one,
    make_next,
    push_next,
)
from playcall.export._render import Dialect, render
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import Const, ExactlyOne, Formula, Next, Not, Var, conj, neg
from playcall.ltl.printers import Style
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "SCHEME", "int_bit_names", "to_tlsf"]

KEYWORDS = words(
    """
    INFO MAIN GLOBAL PARAMETERS DEFINITIONS TITLE DESCRIPTION SEMANTICS TARGET TAGS INPUTS
    OUTPUTS INITIALLY PRESET REQUIRE ASSERT ASSUME GUARANTEE ASSUMPTIONS INVARIANTS
    GUARANTEES Mealy Moore Strict Finite enum true false otherwise X Y G F H O U W R S T
    NOT AND OR IMPLIES EQUIV EQ NEQ LE GE LEQ GEQ ELEM IN PLUS MINUS MUL DIV MOD SIZE SIZEOF
    MIN MAX SUM PROD SETMINUS CAP CUP FORALL EXISTS _
    """
)
SCHEME = NameScheme("TLSF", re.compile(r"[A-Za-z_][A-Za-z0-9_]*"), KEYWORDS)
TLSF_STYLE = Style(
    true="true",
    false="false",
    not_="!",
    next_="X ",
    always="G ",
    eventually="F ",
    and_=" && ",
    or_=" || ",
    implies=" -> ",
    iff=" <-> ",
    one="",
    eq=" == ",
    ne=" != ",
    lt=" < ",
    le=" <= ",
    gt=" > ",
    ge=" >= ",
)


def int_bit_names(var: Variable) -> tuple[str, ...]:
    """The (unescaped) bit names of an integer variable, least significant first."""
    return var.bit_names


class _Signals:
    """The boolean signals of the spec's variables."""

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec

    def signals(self, var: Variable) -> tuple[str, ...]:
        if var.kind == "bool":
            return (var.name,)
        if var.kind == "enum":
            return var.values
        return int_bit_names(var)

    def literal(self, var: Variable, primed: bool, value: int) -> Formula:
        if var.kind == "bool":
            atom = push_next(Var(var.name), primed)
            return atom if value else Not(atom)
        if var.kind == "enum":
            return push_next(Var(var.values[value]), primed)
        return bits_literal(int_bit_names(var), value - var.low, primed)

    def domain(self, var: Variable) -> Formula | None:
        if var.kind == "enum":
            if len(var.values) == 1:
                return Var(var.values[0])
            return expand_exactly_one(ExactlyOne(tuple(Var(v) for v in var.values)))
        if var.kind == "int":
            bits = int_bit_names(var)
            size = var.domain_size
            if size == 1 << len(bits):
                return None
            return conj(neg(bits_literal(bits, o, False)) for o in range(size, 1 << len(bits)))
        return None

    def lower(self, f: Formula) -> Formula:
        f = expand_exactly_one(f)
        f = enum_value_terms(self.spec, f)
        f = push_next(f)
        return expand_compares(self.spec, f, self.literal)


def _quote(text: str) -> str:
    return '"' + " ".join(text.split()).replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_tlsf(spec: GR1Spec, *, strict: bool = False, header: bool = True) -> str:
    """The spec as TLSF text (see the module docstring for ``strict``). Raises
    :class:`~playcall.errors.InputError` for formulas TLSF's GR(1) shape cannot express."""
    items = classify(spec, "TLSF")
    check_slugs_rules(spec, items, "TLSF")
    sig = _Signals(spec)
    names = NameTable(SCHEME, spec.source or spec.name)
    for var in spec.variables:
        names.add_all(sig.signals(var))
    d = Dialect(TLSF_STYLE, names, lambda n: f"X {n}")

    sections: dict[str, list[str]] = {
        k: [] for k in ("INITIALLY", "PRESET", "REQUIRE", "ASSERT", "ASSUME", "GUARANTEE")
    }

    def put(section: str, item: Item | None, text: str, note: str = "") -> None:
        if header and item is not None and item.label:
            sections[section].append(f"// {item.label}{note}")
        elif header and note:
            sections[section].append(f"// {note.strip()}")
        sections[section].append(text + ";")

    def safety(owner: str, item: Item | None, body: Formula, note: str = "") -> None:
        text = render(body, d)
        if strict:
            put("REQUIRE" if owner == "env" else "ASSERT", item, text, note)
        else:
            put("ASSUME" if owner == "env" else "GUARANTEE", item, "G " + _wrap(body, text), note)

    for item in items:
        init_section = "INITIALLY" if item.owner == "env" else "PRESET"
        body = sig.lower(item.body)
        if item.kind == "init":
            put(init_section, item, render(body, d))
        elif item.kind == "liveness":
            section = "ASSUME" if item.owner == "env" else "GUARANTEE"
            put(section, item, "G F " + _wrap(body, render(body, d)))
        elif item.kind == "invariant":
            put(init_section, item, render(body, d), " (invariant, initial state)")
            if strict:
                safety(item.owner, item, sig.lower(make_next(item.body)), " (invariant)")
            else:
                safety(item.owner, item, body, " (invariant)")
        elif item.kind == "pre_state":
            safety(item.owner, item, body, " (pre-state constraint)")
        else:
            safety(item.owner, item, body)
    for var in spec.variables:
        dom = sig.domain(var)
        if dom is None:
            continue
        note = f" range of {var.name}"
        init_section = "INITIALLY" if var.owner == "env" else "PRESET"
        put(init_section, None, render(dom, d), note)
        safety(var.owner, None, push_next(Next(dom)) if strict else dom, note)

    out: list[str] = []
    if header:
        out.extend(header_lines(spec, "TLSF", "//", names))
        out.append("")
    source = spec.source or "-"
    semantics = "Mealy,Strict" if strict else "Mealy"
    out.append("INFO {")
    out.append(f"  TITLE:       {_quote(spec.name or 'playcall spec')}")
    description = f"GR(1) specification of {spec.name} ({source}), exported by playcall"
    out.append(f"  DESCRIPTION: {_quote(description)}")
    out.append(f"  SEMANTICS:   {semantics}")
    out.append("  TARGET:      Mealy")
    out.append("}")
    out.append("")
    out.append("MAIN {")
    for title, owner in (("INPUTS", "env"), ("OUTPUTS", "sys")):
        out.append(f"  {title} {{")
        for var in spec.variables:
            if var.owner != owner:
                continue
            if header and var.kind != "bool":
                what = "one-hot" if var.kind == "enum" else "binary, least significant first"
                out.append(f"    // {var.name} ({what})")
            out.extend(f"    {names(s)};" for s in sig.signals(var))
        out.append("  }")
    for title, lines in sections.items():
        if not lines:
            continue
        out.append(f"  {title} {{")
        out.extend(f"    {line}" for line in lines)
        out.append("  }")
    out.append("}")
    return "\n".join(out) + "\n"


def _wrap(f: Formula, text: str) -> str:
    """``text`` bracketed unless ``f`` is a literal (after a prefix operator)."""
    atomic = isinstance(f, Var | Const) or (isinstance(f, Not | Next) and isinstance(f.arg, Var))
    return text if atomic else f"({text})"
