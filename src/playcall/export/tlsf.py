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
from dataclasses import replace

from playcall.export._lower import bits_literal, bool_literal, expand_compares, lowering
from playcall.export._render import Dialect, render
from playcall.export.contract import Entry, ExportOptions, Job, Lowering, Printer, export_with
from playcall.export.names import NameScheme, NameTable, header_lines, words
from playcall.ltl.ast import Const, ExactlyOne, Formula, Next, Not, Var, conj, neg
from playcall.ltl.printers import ASCII
from playcall.ltl.rewrite import expand_exactly_one, push_next
from playcall.spec.bits import BitLayout
from playcall.spec.model import GR1Spec, Variable

__all__ = ["KEYWORDS", "SCHEME", "TLSF", "Tlsf", "to_tlsf"]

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
TLSF_STYLE = replace(ASCII, and_=" && ", or_=" || ", eq=" == ", one="")


class _Signals:
    """The boolean signals of the spec's variables (an integer's are its layout's bits,
    unescaped, least significant first)."""

    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.layout = BitLayout.of(spec)

    def signals(self, var: Variable) -> tuple[str, ...]:
        if var.kind == "bool":
            return (var.name,)
        if var.kind == "enum":
            return var.values
        return self.layout.names(var.name)

    def literal(self, var: Variable, primed: bool, value: int) -> Formula:
        if var.kind == "bool":
            return bool_literal(var.name, primed, value)
        if var.kind == "enum":
            return push_next(Var(var.values[value]), primed)
        return bits_literal(self.layout.names(var.name), value - var.low, primed)

    def domain(self, var: Variable) -> Formula | None:
        if var.kind == "enum":
            if len(var.values) == 1:
                return Var(var.values[0])
            return expand_exactly_one(ExactlyOne(tuple(Var(v) for v in var.values)))
        if var.kind == "int":
            bits = self.layout.names(var.name)
            size = var.domain_size
            if size == 1 << len(bits):
                return None
            return conj(neg(bits_literal(bits, o, False)) for o in range(size, 1 << len(bits)))
        return None


def _quote(text: str) -> str:
    return '"' + " ".join(text.split()).replace("\\", "\\\\").replace('"', '\\"') + '"'


class Tlsf:
    """The TLSF exporter (:class:`~playcall.export.contract.Exporter`)."""

    name = "tlsf"
    suffix = ".tlsf"
    target = "TLSF"
    liveness_next_outputs = False
    scheme = SCHEME

    def lowering(self, spec: GR1Spec) -> Lowering:
        sig = _Signals(spec)
        return lowering(
            spec, lambda f: expand_compares(spec, f, sig.literal), enum_propositions=False
        )

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        d = Dialect(TLSF_STYLE, names, lambda n: f"X {n}")
        return lambda f: render(f, d)

    def sections(self, job: Job) -> _Sections:
        return _Sections(job)


class _Sections:
    def __init__(self, job: Job) -> None:
        self.job = job
        self.strict = job.options.strict
        self.signals = _Signals(job.spec)
        for var in job.spec.variables:
            job.names.add_all(self.signals.signals(var))
        self.lines: dict[str, list[str]] = {
            k: [] for k in ("INITIALLY", "PRESET", "REQUIRE", "ASSERT", "ASSUME", "GUARANTEE")
        }

    def _put(self, section: str, label: str, text: str, note: str = "") -> None:
        header = self.job.options.header
        if header and label:
            self.lines[section].append(f"// {label}{note}")
        elif header and note:
            self.lines[section].append(f"// {note.strip()}")
        self.lines[section].append(text + ";")

    def _safety(self, owner: str, label: str, body: Formula, note: str = "") -> None:
        text = self.job.render(body)
        if self.strict:
            self._put("REQUIRE" if owner == "env" else "ASSERT", label, text, note)
        else:
            section = "ASSUME" if owner == "env" else "GUARANTEE"
            self._put(section, label, "G " + _wrap(body, text), note)

    def add(self, entry: Entry) -> None:
        render, label, body = self.job.render, entry.label, entry.body
        init_section = "INITIALLY" if entry.owner == "env" else "PRESET"
        if entry.kind == "init":
            self._put(init_section, label, render(body))
        elif entry.kind == "liveness":
            section = "ASSUME" if entry.owner == "env" else "GUARANTEE"
            self._put(section, label, "G F " + _wrap(body, render(body)))
        elif entry.step is not None:  # an invariant
            self._put(init_section, label, render(body), " (invariant, initial state)")
            self._safety(entry.owner, label, entry.step if self.strict else body, " (invariant)")
        elif entry.kind == "pre_state":
            self._safety(entry.owner, label, body, " (pre-state constraint)")
        else:
            self._safety(entry.owner, label, body)

    def variable(self, var: Variable) -> None:
        dom = self.signals.domain(var)
        if dom is None:
            return
        note = f" range of {var.name}"
        init_section = "INITIALLY" if var.owner == "env" else "PRESET"
        self._put(init_section, "", self.job.render(dom), note)
        self._safety(var.owner, "", push_next(Next(dom)) if self.strict else dom, note)

    def text(self) -> str:
        spec, names, header = self.job.spec, self.job.names, self.job.options.header
        out: list[str] = []
        if header:
            out.extend(header_lines(spec, "TLSF", "//", names))
            out.append("")
        source = spec.source or "-"
        semantics = "Mealy,Strict" if self.strict else "Mealy"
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
                out.extend(f"    {names(s)};" for s in self.signals.signals(var))
            out.append("  }")
        for title, lines in self.lines.items():
            if not lines:
                continue
            out.append(f"  {title} {{")
            out.extend(f"    {line}" for line in lines)
            out.append("  }")
        out.append("}")
        return "\n".join(out) + "\n"


TLSF = Tlsf()


def to_tlsf(spec: GR1Spec, *, strict: bool = False, header: bool = True) -> str:
    """The spec as TLSF text (see the module docstring for ``strict``). Raises
    :class:`~playcall.errors.InputError` for formulas TLSF's GR(1) shape cannot express."""
    return export_with(TLSF, spec, ExportOptions(header=header, strict=strict))


def _wrap(f: Formula, text: str) -> str:
    """``text`` bracketed unless ``f`` is a literal (after a prefix operator)."""
    atomic = isinstance(f, Var | Const) or (isinstance(f, Not | Next) and isinstance(f.arg, Var))
    return text if atomic else f"({text})"
