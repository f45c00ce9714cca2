"""The GR(1) specification: the value every later stage consumes.

A GR(1) specification (Piterman, Pnueli and Sa'ar 2006; Bloem et al. 2012) is

    (θe ∧ □ρe ∧ ⋀ □◇Je)  →  (θs ∧ □ρs ∧ ⋀ □◇Js)

with six parts: environment/system × initial condition / safety / liveness.
Step semantics are Mealy, as in slugs: at each step the environment picks the next
input values, then the system picks the next output values knowing them.

Storage conventions (so that the engine never has to strip temporal operators):

* ``*_init`` formulas are state formulas (no X, no G).
* ``*_safety`` formulas are the *bodies* ρ of □ρ: over current and next (``Next``)
  variables. Environment safety may only mention *next* values of environment
  variables; system safety may mention next values of both.
* ``*_liveness`` formulas are the bodies J of □◇J, over current variables (the engine
  also accepts next values, as slugs does).

Every formula carries its provenance: which play, contingency, map entry, template or
user formula produced it, and where that is in the source file.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal, TypeAlias

from playcall.errors import SourceLocation
from playcall.ltl.ast import Always, Eventually, Formula
from playcall.spec.bits import bit_name, width_for

Owner: TypeAlias = Literal["env", "sys"]
VarKind: TypeAlias = Literal["bool", "int", "enum"]
Part: TypeAlias = Literal[
    "env_init", "env_safety", "env_liveness", "sys_init", "sys_safety", "sys_liveness"
]
PARTS: tuple[Part, ...] = (
    "env_init",
    "env_safety",
    "env_liveness",
    "sys_init",
    "sys_safety",
    "sys_liveness",
)


def part_body(formula: Formula, part: Part) -> Formula:
    """The body a part stores: ρ of a safety formula written □ρ, J of a liveness formula
    written □◇J; any other formula as it is (the parts store bodies, and a formula given
    with its temporal wrapper means the same)."""
    if part.endswith("safety") and isinstance(formula, Always):
        return formula.arg
    if (
        part.endswith("liveness")
        and isinstance(formula, Always)
        and isinstance(formula.arg, Eventually)
    ):
        return formula.arg.arg
    return formula


# What a variable stands for in the playbook (None for imported specs).
Role: TypeAlias = Literal["command", "mission", "health", "behavior", "region", "other"]


@dataclass(frozen=True, slots=True)
class Variable:
    """A specification variable.

    * ``bool``: a proposition.
    * ``int``: an integer in ``[low, high]``.
    * ``enum``: an integer in ``[0, len(values) - 1]`` whose values have names; each name
      is also a proposition (``R_BC`` means ``region = index("R_BC")``). A playbook's
      regions are one enum variable, which makes "exactly one region" hold by
      construction.
    """

    name: str
    owner: Owner
    kind: VarKind = "bool"
    low: int = 0
    high: int = 1
    values: tuple[str, ...] = ()
    role: Role = "other"
    description: str = ""

    def __post_init__(self) -> None:
        if self.kind == "enum":
            assert self.values and self.low == 0 and self.high == len(self.values) - 1
        assert self.low <= self.high

    @property
    def domain_size(self) -> int:
        return self.high - self.low + 1

    @property
    def bit_width(self) -> int:
        """The bits that encode the variable: 1 for a boolean, ``ceil(log2(domain_size))``
        otherwise (0 for a single value, a constant). The primitive that
        :class:`~playcall.spec.bits.BitLayout` builds on; offsets and totals come from
        ``BitLayout.of(spec)``."""
        return 1 if self.kind == "bool" else width_for(self.domain_size)

    @property
    def bit_names(self) -> tuple[str, ...]:
        """The names of its bits, least significant first: the variable's own name for a
        boolean, ``name@0``, ``name@1``, ... otherwise (slugs' names, without the range
        slugsin gives its first bit). The primitive that
        :class:`~playcall.spec.bits.BitLayout` builds on."""
        if self.kind == "bool":
            return (self.name,)
        return tuple(bit_name(self.name, k) for k in range(self.bit_width))


@dataclass(frozen=True, slots=True)
class Provenance:
    """Where a formula came from, in the playbook's own terms.

    ``kind`` is one of: ``map`` (region adjacency, template (1)/(8)), ``play`` (templates
    (2)–(4)), ``mutex`` (one play at a time, (5)), ``initial`` ((6)), ``contingency``
    ((7)), ``assumption`` / ``guarantee`` (user formulas), ``sensor`` (a sensor's
    shorthand assumption), ``behavior`` (an exclusivity or merge constraint),
    ``imported`` (a formula read from a slugs file).
    """

    kind: str
    name: str = ""  # play command, contingency label, region, sensor, behavior ...
    template: str = ""  # "(2)", "(3)", "(4)", "(5)", "(6)", "(7)", "(8)", "" for user
    location: SourceLocation | None = None
    detail: str = ""

    def describe(self) -> str:
        parts = [self.kind]
        if self.name:
            parts.append(self.name)
        text = " ".join(parts)
        if self.template:
            text += f" {self.template}"
        if self.location is not None and self.location.line:
            text += f" @ {self.location}"
        return text


@dataclass(frozen=True, slots=True)
class SpecFormula:
    """A formula of one part of the spec with the provenance of every source that made it
    (a merged biconditional has one entry per play or contingency that uses the
    behavior)."""

    formula: Formula
    provenance: tuple[Provenance, ...] = ()
    label: str = ""  # a short stable identifier, e.g. "play:TrackTargetBC:liveness"


@dataclass(frozen=True, slots=True)
class GR1Spec:
    name: str
    variables: tuple[Variable, ...]
    env_init: tuple[SpecFormula, ...] = ()
    env_safety: tuple[SpecFormula, ...] = ()
    env_liveness: tuple[SpecFormula, ...] = ()
    sys_init: tuple[SpecFormula, ...] = ()
    sys_safety: tuple[SpecFormula, ...] = ()
    sys_liveness: tuple[SpecFormula, ...] = ()
    options: tuple[tuple[str, str], ...] = field(default=())  # compiler options used
    source: str = ""  # the file the spec was compiled or imported from

    def part(self, name: Part) -> tuple[SpecFormula, ...]:
        result: tuple[SpecFormula, ...] = getattr(self, name)
        return result

    def parts(self) -> Iterator[tuple[Part, tuple[SpecFormula, ...]]]:
        for name in PARTS:
            yield name, self.part(name)

    def variable(self, name: str) -> Variable:
        for var in self.variables:
            if var.name == name:
                return var
        raise KeyError(name)

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == "env")

    @property
    def outputs(self) -> tuple[Variable, ...]:
        return tuple(v for v in self.variables if v.owner == "sys")

    def enum_value(self, proposition: str) -> tuple[Variable, int] | None:
        """If ``proposition`` names a value of an enum variable, that variable and index."""
        for var in self.variables:
            if var.kind == "enum" and proposition in var.values:
                return var, var.values.index(proposition)
        return None
