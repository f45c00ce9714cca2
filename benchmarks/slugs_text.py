"""Print a GR1Spec as ``.structuredslugs`` text (for comparing generated benchmarks with
the reference files and for feeding other tools).

Style as in the reference files: every binary operator parenthesized, left-nested chains,
``!(x)`` negations, primes on variables. Formulas built by
:func:`playcall.export.slugs_import.pre_state` are printed without the marker (slugs'
own meaning of a TRANS line without primes is the pre-state constraint). A safety body
without next values (a GR1Spec invariant) is printed as it is in the TRANS section,
which slugs reads as a pre-state constraint: the same realizability unless a player can
be left without a legal move (see the importer's docstring). Enumerations become integer
variables ``name:0...k-1``; an enumeration value used as a proposition becomes
``name = k``.
"""

from __future__ import annotations

from playcall.export.slugs_import import strip_pre_state
from playcall.ltl.ast import (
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
    neg,
)
from playcall.spec.model import GR1Spec

_SECTION = {
    "env_init": "ENV_INIT",
    "sys_init": "SYS_INIT",
    "env_safety": "ENV_TRANS",
    "sys_safety": "SYS_TRANS",
    "env_liveness": "ENV_LIVENESS",
    "sys_liveness": "SYS_LIVENESS",
}
_ORDER = ("env_init", "sys_init", "env_safety", "sys_safety", "env_liveness", "sys_liveness")


class _Printer:
    def __init__(self, spec: GR1Spec) -> None:
        self.spec = spec

    def formula(self, f: Formula, primed: bool = False) -> str:
        p = "'" if primed else ""
        if isinstance(f, Const):
            return "TRUE" if f.value else "FALSE"
        if isinstance(f, Var):
            found = self.spec.enum_value(f.name)
            if found is not None:
                var, index = found
                return f"{var.name}{p} = {index}"
            return f.name + p
        if isinstance(f, Not):
            return f"!({self.formula(f.arg, primed)})"
        if isinstance(f, Next):
            if primed:
                raise ValueError("nested next operators cannot be printed for slugs")
            return self.formula(f.arg, True)
        if isinstance(f, And | Or):
            op = " & " if isinstance(f, And) else " | "
            text = self.formula(f.args[0], primed)
            for arg in f.args[1:]:
                text = f"({text}{op}{self.formula(arg, primed)})"
            return text
        if isinstance(f, Implies):
            return f"({self.formula(f.left, primed)} -> {self.formula(f.right, primed)})"
        if isinstance(f, Iff):
            return f"({self.formula(f.left, primed)} <-> {self.formula(f.right, primed)})"
        if isinstance(f, ExactlyOne):
            options = [
                conj([arg, *(neg(other) for j, other in enumerate(f.args) if j != i)])
                for i, arg in enumerate(f.args)
            ]
            return self.formula(disj(options), primed)
        if isinstance(f, Compare):
            return f"{self.term(f.left, primed)} {f.op} {self.term(f.right, primed)}"
        raise ValueError(f"{type(f).__name__} cannot be printed in a slugs section")

    def term(self, t: Term, primed: bool) -> str:
        if isinstance(t, IntConst):
            if t.value < 0:
                raise ValueError("slugs has no negative numerals")
            return str(t.value)
        if isinstance(t, IntVar):
            return t.name + ("'" if (t.primed or primed) else "")
        if isinstance(t, Arith):
            return f"({self.term(t.left, primed)} {t.op} {self.term(t.right, primed)})"
        raise ValueError(f"unknown term {t!r}")


def to_structuredslugs(spec: GR1Spec) -> str:
    """The spec as ``.structuredslugs`` text, sections in the reference files' order."""
    printer = _Printer(spec)
    out: list[str] = []
    for title, owner in (("INPUT", "env"), ("OUTPUT", "sys")):
        out.append(f"[{title}]")
        for var in spec.variables:
            if var.owner != owner:
                continue
            out.append(var.name if var.kind == "bool" else f"{var.name}:{var.low}...{var.high}")
        out.append("")
    for part in _ORDER:
        out.append(f"[{_SECTION[part]}]")
        for item in spec.part(part):  # type: ignore[arg-type]
            body, _ = strip_pre_state(item.formula)
            out.append(printer.formula(body))
        out.append("")
    return "\n".join(out).rstrip("\n") + "\n"
