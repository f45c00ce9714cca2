"""Export a :class:`GR1Spec` as slugs' internal ``.slugsin`` format.

Read back by :func:`playcall.export.slugs_import.parse_slugsin` (and by slugs itself).
The format has boolean variables only and formulas in Polish notation (``! & | ^``,
``1`` ``0``, primes for next values, memory buffers ``$ N f0 ... fN-1`` with references
``? i``). The mapping:

* An integer or enum variable ``x`` with range ``low...high`` is ``w = ceil(log2(high -
  low + 1))`` bits named as slugs' own compiler names them: ``x@0.low.high`` (weight 1,
  carrying the range) and ``x@1``, ``x@2``, ... (weights 2, 4, ...), holding the offset
  ``x - low`` -- the same encoding as playcall's engine (:mod:`playcall.symbolic.context`).
  A range whose size is not a power of two gets slugs' "variable limits": the owner's INIT
  and TRANS exclude the unused bit patterns (over next bits in TRANS).
* An enum value used as a proposition (``R_BC``) is the bit pattern of its index;
  a comparison (``x' <= x + 1``) is the disjunction of the bit patterns of the value
  combinations that satisfy it, with exact integer arithmetic as in the engine.
* Invariants, pre-state formulas and ``one(...)`` as in
  :mod:`playcall.export.structuredslugs`: an invariant is its body over next values in
  TRANS plus the body in the owner's INIT.
* A subformula used more than once in a line is written once in a ``$`` buffer.
"""

from __future__ import annotations

import re

from playcall.export._lower import bits_literal, bool_literal, expand_compares, lowering
from playcall.export._slugs import SlugsLayout
from playcall.export.contract import Entry, ExportOptions, Job, Lowering, Printer, export_with
from playcall.export.names import NameScheme, NameTable, header_lines
from playcall.ltl.ast import And, Const, Formula, Iff, Implies, Next, Not, Or, Var, conj, neg
from playcall.spec.bits import BitLayout
from playcall.spec.model import GR1Spec, Variable

__all__ = ["SCHEME", "SLUGSIN", "Slugsin", "bit_names", "to_slugsin"]

SCHEME = NameScheme("slugsin", re.compile(r"[A-Za-z_.][A-Za-z0-9_.@\-]*"))


def bit_names(var: Variable) -> tuple[str, ...]:
    """slugs' names of the bits of an integer or enum variable, least significant first
    (``x@0.low.high``, ``x@1``, ...); empty for a single-value range."""
    return _ranged(var, var.bit_names)


def _ranged(var: Variable, names: tuple[str, ...]) -> tuple[str, ...]:
    """The layout's bit names with slugs' range on the first bit."""
    return tuple(f"{n}.{var.low}.{var.high}" if k == 0 else n for k, n in enumerate(names))


class _Bits:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.bits = {
            b.name: _ranged(b.variable, b.names)
            for b in BitLayout.of(spec)
            if b.variable.kind != "bool"
        }

    def literal(self, var: Variable, primed: bool, value: int) -> Formula:
        if var.kind == "bool":
            return bool_literal(var.name, primed, value)
        return bits_literal(self.bits[var.name], value - var.low, primed)

    def domain(self, var: Variable, primed: bool) -> Formula | None:
        """The variable limits of a range whose size is not a power of two."""
        bits = self.bits.get(var.name, ())
        size = var.domain_size
        if var.kind == "bool" or size == 1 << len(bits):
            return None
        return conj(
            neg(bits_literal(bits, offset, primed)) for offset in range(size, 1 << len(bits))
        )


class _Prefix:
    """Polish notation of one line, sharing repeated subformulas through a ``$`` buffer."""

    def __init__(self, names: NameTable) -> None:
        self.names = names

    def line(self, f: Formula) -> str:
        counts: dict[Formula, int] = {}
        order: list[Formula] = []
        self._count(f, counts, order)
        shared = [g for g in order if counts[g] > 1 and g is not f]
        if not shared:
            return self._print(f, {})
        index: dict[Formula, int] = {}
        members: list[str] = []
        for g in shared:  # post-order: a member only refers to earlier members
            members.append(self._print(g, index))
            index[g] = len(index)
        members.append(self._print(f, index))
        return f"$ {len(members)} " + " ".join(members)

    def _count(self, f: Formula, counts: dict[Formula, int], order: list[Formula]) -> None:
        if _atomic(f):
            return
        seen = f in counts
        counts[f] = counts.get(f, 0) + 1
        if seen:
            return
        for child in f.children():
            self._count(child, counts, order)
        order.append(f)

    def _print(self, f: Formula, index: dict[Formula, int]) -> str:
        if f in index:
            return f"? {index[f]}"
        if isinstance(f, Const):
            return "1" if f.value else "0"
        if isinstance(f, Var):
            return self.names(f.name)
        if isinstance(f, Next):
            assert isinstance(f.arg, Var)
            return self.names(f.arg.name) + "'"
        if isinstance(f, Not):
            return "! " + self._print(f.arg, index)
        if isinstance(f, And | Or):
            op = "&" if isinstance(f, And) else "|"
            parts = [self._print(a, index) for a in f.args]
            return " ".join([op] * (len(parts) - 1) + parts)  # left-nested
        if isinstance(f, Implies):
            return f"| ! {self._print(f.left, index)} {self._print(f.right, index)}"
        if isinstance(f, Iff):
            return f"! ^ {self._print(f.left, index)} {self._print(f.right, index)}"
        raise ValueError(f"cannot print {type(f).__name__} in slugsin")


def _atomic(f: Formula) -> bool:
    return isinstance(f, Const | Var) or (isinstance(f, Next) and isinstance(f.arg, Var))


class Slugsin:
    """The ``.slugsin`` exporter (:class:`~playcall.export.contract.Exporter`)."""

    name = "slugsin"
    suffix = ".slugsin"
    target = "slugsin"
    liveness_next_outputs = True
    scheme = SCHEME

    def lowering(self, spec: GR1Spec) -> Lowering:
        bits = _Bits(spec)
        return lowering(
            spec, lambda f: expand_compares(spec, f, bits.literal), enum_propositions=True
        )

    def printer(self, spec: GR1Spec, names: NameTable) -> Printer:
        return _Prefix(names).line

    def sections(self, job: Job) -> _Sections:
        return _Sections(job)


class _Sections:
    def __init__(self, job: Job) -> None:
        self.job = job
        self.bits = _Bits(job.spec)
        self.layout = SlugsLayout()
        for var in job.spec.variables:
            if var.kind == "bool":
                job.names.add(var.name)
            else:
                job.names.add_all(self.bits.bits[var.name])

    def _note(self, target: list[str], entry: Entry, text: str) -> None:
        if self.job.options.header and entry.label:
            target.append(f"# {entry.label}{text}")

    def add(self, entry: Entry) -> None:
        line, layout = self.job.render, self.layout
        target = layout.lines[entry.part]
        if entry.step is not None:  # an invariant
            late = layout.late_init[layout.init_part(entry.owner)]
            self._note(target, entry, " (invariant: next state)")
            target.append(line(entry.step))
            self._note(late, entry, " (invariant: initial state)")
            late.append(line(entry.body))
            return
        self._note(target, entry, " (pre-state)" if entry.kind == "pre_state" else "")
        target.append(line(entry.body))

    def variable(self, var: Variable) -> None:
        init_limit = self.bits.domain(var, False)
        trans_limit = self.bits.domain(var, True)
        if init_limit is None or trans_limit is None:
            return
        late = self.layout.late_init[self.layout.init_part(var.owner)]
        trans = self.layout.lines[self.layout.trans_part(var.owner)]
        if self.job.options.header:
            late.append(f"# range of {var.name}: {var.low}...{var.high}")
            trans.append(f"# range of {var.name}: {var.low}...{var.high}")
        late.append(self.job.render(init_limit))
        trans.append(self.job.render(trans_limit))

    def text(self) -> str:
        spec, names, header = self.job.spec, self.job.names, self.job.options.header
        declarations: dict[str, list[str]] = {"env": [], "sys": []}
        for var in spec.variables:
            lines = declarations[var.owner]
            if var.kind == "bool":
                lines.append(names(var.name))
                continue
            if header:
                what = f"{var.name}:{var.low}...{var.high}"
                if var.kind == "enum":
                    what += " (" + ", ".join(f"{i} = {v}" for i, v in enumerate(var.values)) + ")"
                lines.append(f"# {what}, bits least significant first, holding the offset")
            lines.extend(names(b) for b in self.bits.bits[var.name])
        head = header_lines(spec, "slugsin", "#", names) if header else []
        return self.layout.text(head, declarations["env"], declarations["sys"])


SLUGSIN = Slugsin()


def to_slugsin(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as ``.slugsin`` text. Raises :class:`~playcall.errors.InputError` for
    formulas slugs cannot express."""
    return export_with(SLUGSIN, spec, ExportOptions(header=header))
