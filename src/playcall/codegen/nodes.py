"""What both BDD builders of the ``bdd`` mode share: the step's bit vector, the exported
node table and the export itself.

The generated code walks decision diagrams over one bit vector per step: the current
valuation of every variable (spec order), the goal counter, the next inputs (input order),
each value encoded as ``value - low`` least significant bit first; the variables' widths
and order are the spec's :class:`~playcall.spec.bits.BitLayout`. :mod:`playcall.codegen.bdd`
builds the diagrams from an explicit machine, :mod:`playcall.codegen.symbolic` from a
symbolic controller's BDDs; both export them with :func:`export_nodes` as a table of nodes
``(bit, low, high)`` without complement edges: node 0 is *false*, node 1 *true*, and a
walk from a root reads one bit per node and ends at a terminal after at most
``bit_count`` nodes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from playcall.spec.bits import BitLayout, width_for

__all__ = ["BitField", "NodeTable", "StepBits", "export_nodes"]


@dataclass(frozen=True, slots=True)
class BitField:
    position: int  # variable position, or -1 for the goal counter
    offset: int  # first bit in the bit vector
    width: int
    low: int


@dataclass(frozen=True, slots=True)
class StepBits:
    """The fields of the step's bit vector: (current valuation, goal counter, next
    inputs), contiguous in this order."""

    current: tuple[BitField, ...]  # every variable, spec order
    goal: BitField
    next_inputs: tuple[BitField, ...]  # the inputs, input order
    bit_count: int

    @classmethod
    def of(cls, layout: BitLayout, goal_count: int) -> StepBits:
        current = tuple(BitField(b.position, b.offset, b.width, b.low) for b in layout)
        goal = BitField(-1, layout.state_bits, width_for(goal_count), 0)
        start = goal.offset + goal.width
        next_inputs = tuple(
            BitField(b.position, start + b.owner_offset, b.width, b.low) for b in layout.inputs
        )
        return cls(current, goal, next_inputs, start + layout.input_bits)


@dataclass(frozen=True)
class NodeTable:
    """The exported step functions over the bit vector of :class:`StepBits`: ``defined``
    (the next inputs are admissible), per output (output order) and per bit of the goal
    counter the roots of its bits, least significant first."""

    bit_count: int
    current: tuple[BitField, ...]  # every variable, spec order
    goal: BitField
    next_inputs: tuple[BitField, ...]  # the inputs, input order
    var: tuple[int, ...]  # per node: bit index (terminals: bit_count)
    low: tuple[int, ...]
    high: tuple[int, ...]
    defined: int  # root
    outputs: tuple[tuple[int, ...], ...]  # per output (output order): roots, LSB first
    goal_roots: tuple[int, ...]
    goal_count: int

    @property
    def node_count(self) -> int:
        return len(self.var)

    def evaluate(self, root: int, bits: Sequence[int]) -> int:
        node = root
        for _ in range(self.bit_count + 1):
            if node <= 1:
                break
            node = self.high[node] if bits[self.var[node]] else self.low[node]
        return node


Nodes = tuple[list[int], list[int], list[int], list[int]]


def export_nodes(
    bdd: Any,
    roots: Sequence[Any],
    bit_of: Callable[[str], int],
    bit_count: int,
    *,
    low_first: bool,
) -> Nodes:
    """The nodes below ``roots`` as ``(bit, low, high)`` lists without complement edges,
    children before parents, numbered depth first from the roots in order, and the
    roots' numbers. ``bit_of`` maps a BDD variable to its bit; ``low_first`` visits a
    node's low child before its high child (the explicit builder numbers high first: each
    keeps its order, so that generated code does not change)."""
    number: dict[int, int] = {int(bdd.false): 0, int(bdd.true): 1}
    var_of = [bit_count, bit_count]
    low_of = [0, 1]
    high_of = [0, 1]
    for root in roots:
        stack: list[Any] = [root]
        while stack:
            u = stack[-1]
            key = int(u)
            if key in number:
                stack.pop()
                continue
            low, high = u.low, u.high
            if u.negated:
                low, high = ~low, ~high
            pending = (high, low) if low_first else (low, high)
            missing = [w for w in pending if int(w) not in number]
            if missing:
                stack.extend(missing)
                continue
            stack.pop()
            number[key] = len(var_of)
            var_of.append(bit_of(u.var))
            low_of.append(number[int(low)])
            high_of.append(number[int(high)])
    return var_of, low_of, high_of, [number[int(u)] for u in roots]
