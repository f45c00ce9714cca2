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

from playcall.export._lower import (
    Item,
    bits_literal,
    check_slugs_rules,
    classify,
    enum_value_terms,
    expand_compares,
    expand_exactly_one,
    lower_enum_values,
    make_next,
    push_next,
)
from playcall.export.names import NameScheme, NameTable, header_lines
from playcall.ltl.ast import (
    And,
    Const,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Var,
    conj,
    neg,
)
from playcall.spec.model import GR1Spec, Part, Variable

__all__ = ["SCHEME", "bit_names", "to_slugsin"]

SCHEME = NameScheme("slugsin", re.compile(r"[A-Za-z_.][A-Za-z0-9_.@\-]*"))
_SECTION: dict[Part, str] = {
    "env_init": "ENV_INIT",
    "sys_init": "SYS_INIT",
    "env_safety": "ENV_TRANS",
    "sys_safety": "SYS_TRANS",
    "env_liveness": "ENV_LIVENESS",
    "sys_liveness": "SYS_LIVENESS",
}
_ORDER: tuple[Part, ...] = tuple(_SECTION)
_INIT_PARTS: tuple[Part, ...] = ("env_init", "sys_init")


def bit_names(var: Variable) -> tuple[str, ...]:
    """slugs' names of the bits of an integer or enum variable, least significant first
    (``x@0.low.high``, ``x@1``, ...); empty for a single-value range."""
    names = var.bit_names
    return tuple(f"{n}.{var.low}.{var.high}" if k == 0 else n for k, n in enumerate(names))


class _Bits:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec
        self.bits = {v.name: bit_names(v) for v in spec.variables if v.kind != "bool"}

    def literal(self, var: Variable, primed: bool, value: int) -> Formula:
        if var.kind == "bool":
            atom = push_next(Var(var.name), primed)
            return atom if value else Not(atom)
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

    def lower(self, f: Formula) -> Formula:
        f = expand_exactly_one(f)
        f = lower_enum_values(self.spec, f)
        f = enum_value_terms(self.spec, f)
        f = push_next(f)
        return expand_compares(self.spec, f, self.literal)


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


def to_slugsin(spec: GR1Spec, *, header: bool = True) -> str:
    """The spec as ``.slugsin`` text. Raises :class:`~playcall.errors.InputError` for
    formulas slugs cannot express."""
    items = classify(spec, "slugsin")
    check_slugs_rules(spec, items, "slugsin", liveness_next_outputs=True)
    bits = _Bits(spec)
    names = NameTable(SCHEME, spec.source or spec.name)
    for var in spec.variables:
        if var.kind == "bool":
            names.add(var.name)
        else:
            names.add_all(bits.bits[var.name])
    printer = _Prefix(names)
    sections: dict[Part, list[str]] = {part: [] for part in _ORDER}
    extra_init: dict[Part, list[str]] = {p: [] for p in _INIT_PARTS}

    def note(target: list[str], item: Item, text: str) -> None:
        if header and item.label:
            target.append(f"# {item.label}{text}")

    for item in items:
        body = bits.lower(item.body)
        if item.kind == "invariant":
            own: Part = "env_init" if item.owner == "env" else "sys_init"
            note(sections[item.part], item, " (invariant: next state)")
            sections[item.part].append(printer.line(bits.lower(make_next(item.body))))
            note(extra_init[own], item, " (invariant: initial state)")
            extra_init[own].append(printer.line(body))
            continue
        note(sections[item.part], item, " (pre-state)" if item.kind == "pre_state" else "")
        sections[item.part].append(printer.line(body))
    for var in spec.variables:
        own_init: Part = "env_init" if var.owner == "env" else "sys_init"
        own_trans: Part = "env_safety" if var.owner == "env" else "sys_safety"
        init_limit = bits.domain(var, False)
        trans_limit = bits.domain(var, True)
        if init_limit is None or trans_limit is None:
            continue
        if header:
            extra_init[own_init].append(f"# range of {var.name}: {var.low}...{var.high}")
            sections[own_trans].append(f"# range of {var.name}: {var.low}...{var.high}")
        extra_init[own_init].append(printer.line(init_limit))
        sections[own_trans].append(printer.line(trans_limit))
    for init_part in _INIT_PARTS:
        sections[init_part].extend(extra_init[init_part])

    out: list[str] = []
    if header:
        out.extend(header_lines(spec, "slugsin", "#", names))
        out.append("")
    for title, owner in (("INPUT", "env"), ("OUTPUT", "sys")):
        out.append(f"[{title}]")
        for var in spec.variables:
            if var.owner != owner:
                continue
            if var.kind == "bool":
                out.append(names(var.name))
                continue
            if header:
                what = f"{var.name}:{var.low}...{var.high}"
                if var.kind == "enum":
                    what += " (" + ", ".join(f"{i} = {v}" for i, v in enumerate(var.values)) + ")"
                out.append(f"# {what}, bits least significant first, holding the offset")
            out.extend(names(b) for b in bits.bits[var.name])
        out.append("")
    for part in _ORDER:
        out.append(f"[{_SECTION[part]}]")
        out.extend(sections[part])
        out.append("")
    return "\n".join(out).rstrip("\n") + "\n"
