"""The bits of a specification's variables: one layout for the BDD encoder, the exporters,
code generation and the command line's summaries.

* A ``bool`` variable is one bit with the variable's own name.
* An ``int`` or ``enum`` variable with domain ``[low, high]`` is ``w = ceil(log2(high - low
  + 1))`` bits ``name@0`` … ``name@{w-1}`` (``name@k`` has weight ``2**k``) holding the
  unsigned offset ``value - low``, as slugs' bit vectors; a variable with a single value
  has no bits (it is a constant).

:class:`BitLayout` places the bits of every variable in three bit vectors: the *state*
vector (every variable in the spec's order), the *input* vector (the environment's
variables in order) and the *output* vector (the system's). The width and names of one
variable are :attr:`Variable.bit_width <playcall.spec.model.Variable.bit_width>` and
:attr:`Variable.bit_names <playcall.spec.model.Variable.bit_names>`, built on
:func:`width_for` and :func:`bit_name`; everything that needs offsets or totals takes them
from ``BitLayout.of(spec)``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from playcall.spec.model import GR1Spec, Owner, Variable

__all__ = ["BitLayout", "VarBits", "bit_name", "width_for"]


def width_for(count: int) -> int:
    """The bits of an unsigned code of ``count`` values, ``ceil(log2(count))``: 0 for one
    value, 1 for two, 2 for three or four ... (also the width of codegen's goal counter)."""
    return (count - 1).bit_length()


def bit_name(name: str, k: int) -> str:
    """The name of bit ``k`` (weight ``2**k``) of the integer or enum variable ``name``."""
    return f"{name}@{k}"


@dataclass(frozen=True, slots=True)
class VarBits:
    """Where one variable's bits are: ``names`` least significant first, ``offset`` the
    first bit in the state vector, ``owner_offset`` the first bit in its owner's vector
    (inputs for ``env``, outputs for ``sys``)."""

    variable: Variable
    position: int  # index in the spec's variables
    offset: int
    owner_offset: int
    names: tuple[str, ...]

    @property
    def name(self) -> str:
        return self.variable.name

    @property
    def owner(self) -> Owner:
        return self.variable.owner

    @property
    def width(self) -> int:
        return len(self.names)

    @property
    def low(self) -> int:
        return self.variable.low

    @property
    def msb_first(self) -> tuple[str, ...]:
        """The bit names, most significant first (the BDD context's declaration order)."""
        return self.names[::-1]

    def code_bits(self, value: int) -> tuple[bool, ...]:
        """The bits (least significant first) of ``value``'s offset ``value - low``."""
        code = value - self.variable.low
        return tuple(bool((code >> k) & 1) for k in range(len(self.names)))


@dataclass(frozen=True)
class BitLayout:
    """The bits of a list of variables (see the module docstring): per variable its
    :class:`VarBits`, and the sizes of the input, output and state vectors."""

    variables: tuple[VarBits, ...]
    input_bits: int
    output_bits: int
    _by_name: dict[str, VarBits] = field(repr=False, compare=False)

    @classmethod
    def of(cls, spec: GR1Spec) -> BitLayout:
        """The layout of ``spec``'s variables."""
        return cls.of_variables(spec.variables)

    @classmethod
    def of_variables(cls, variables: Iterable[Variable]) -> BitLayout:
        """The layout of ``variables`` (in this order)."""
        placed: list[VarBits] = []
        offset = 0
        owned = {"env": 0, "sys": 0}
        for position, var in enumerate(variables):
            names = var.bit_names
            placed.append(VarBits(var, position, offset, owned[var.owner], names))
            offset += len(names)
            owned[var.owner] += len(names)
        return cls(tuple(placed), owned["env"], owned["sys"], {b.name: b for b in placed})

    @property
    def state_bits(self) -> int:
        """The bits of the state vector: every variable's (current values only)."""
        return self.input_bits + self.output_bits

    @property
    def inputs(self) -> tuple[VarBits, ...]:
        return tuple(b for b in self.variables if b.owner == "env")

    @property
    def outputs(self) -> tuple[VarBits, ...]:
        return tuple(b for b in self.variables if b.owner == "sys")

    def __getitem__(self, name: str) -> VarBits:
        return self._by_name[name]

    def __iter__(self) -> Iterator[VarBits]:
        return iter(self.variables)

    def __len__(self) -> int:
        return len(self.variables)

    def width(self, name: str) -> int:
        return self._by_name[name].width

    def names(self, name: str) -> tuple[str, ...]:
        """The bit names of variable ``name``, least significant first."""
        return self._by_name[name].names
