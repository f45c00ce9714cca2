"""BDDs as a portable node table (the symbolic part of controller files).

A table lists the bits in level order (top first) and the nodes bottom-up, so that every
node's children come before it::

    bits  = ["region@1", "region@1'", "Fuel", "Fuel'", ...]
    nodes = [level, low, high,  level, low, high, ...]      # node 1, node 2, ...

A *reference* to a function is ``2 * k + c``: node ``k`` (``0`` is the constant *true*),
complemented when ``c = 1``; so ``0`` is *true* and ``1`` is *false*. Node ``k`` (k ≥ 1)
stands for ``if bits[level] then high else low``; ``high`` is never complemented (CUDD's
canonical form). The table is independent of CUDD and of any process: a reader builds the
functions back bottom-up (:func:`load_nodes`), or evaluates them directly
(:meth:`NodeTable.evaluate`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from playcall.symbolic.backend import Node

__all__ = ["NodeTable", "NodeTableError", "dump_nodes", "load_nodes"]


class NodeTableError(ValueError):
    """A malformed node table."""


@dataclass(frozen=True, slots=True)
class NodeTable:
    bits: tuple[str, ...]
    nodes: tuple[int, ...]  # flat: level, low, high per node
    roots: tuple[int, ...]

    @property
    def node_count(self) -> int:
        return len(self.nodes) // 3

    def check(self) -> None:
        """Raise :class:`NodeTableError` unless every reference points backwards and every
        level is valid and below its children's levels."""
        nodes = self.nodes
        if len(nodes) % 3:
            raise NodeTableError("the node list's length is not a multiple of 3")
        count = len(nodes) // 3
        nbits = len(self.bits)
        levels = [nbits]  # the terminal is below every level
        for k in range(count):
            level, low, high = nodes[3 * k], nodes[3 * k + 1], nodes[3 * k + 2]
            if not 0 <= level < nbits:
                raise NodeTableError(f"node {k + 1} has level {level} outside 0..{nbits - 1}")
            for ref in (low, high):
                if not 0 <= ref < 2 * (k + 1):
                    raise NodeTableError(f"node {k + 1} refers to a later or missing node")
                if levels[ref >> 1] <= level:
                    raise NodeTableError(f"node {k + 1} is not above its children")
            if high & 1:
                raise NodeTableError(f"node {k + 1} has a complemented high edge")
            levels.append(level)
        for ref in self.roots:
            if not 0 <= ref < 2 * (count + 1):
                raise NodeTableError(f"root {ref} refers to a missing node")

    def evaluate(self, root: int, values: Mapping[str, bool]) -> bool:
        """The value of a root at an assignment of (at least) its support's bits."""
        index = {b: i for i, b in enumerate(self.bits)}
        nodes = self.nodes
        ref = root
        negated = False
        while ref >> 1:
            k = (ref >> 1) - 1
            negated ^= bool(ref & 1)
            bit = self.bits[nodes[3 * k]]
            if bit not in index or bit not in values:
                raise KeyError(bit)
            ref = nodes[3 * k + 2] if values[bit] else nodes[3 * k + 1]
        return (not negated) ^ bool(ref & 1)


def dump_nodes(bdd: Any, roots: Sequence[Node]) -> NodeTable:
    """The node table of ``roots`` in the ``dd.cudd`` manager ``bdd`` (shared nodes once)."""
    bits = tuple(bdd.var_at_level(level) for level in range(len(bdd.vars)))
    true_pointer = int(bdd.true)
    number: dict[int, int] = {}
    flat: list[int] = []

    def reference(u: Any) -> int:
        pointer = int(u)
        regular = pointer & ~1
        if regular == true_pointer & ~1:
            return (pointer ^ true_pointer) & 1
        return (number[regular] << 1) | (pointer & 1)

    for root in roots:
        stack: list[tuple[Any, bool]] = [(root, False)]
        while stack:
            u, expanded = stack.pop()
            regular = int(u) & ~1
            if regular == true_pointer & ~1 or regular in number:
                continue
            low, high = u.low, u.high
            if expanded:
                number[regular] = len(number) + 1
                flat.extend((u.level, reference(low), reference(high)))
                continue
            stack.append((u, True))
            for child in (high, low):
                if (int(child) & ~1) not in number and (int(child) & ~1) != true_pointer & ~1:
                    stack.append((child, False))
    return NodeTable(bits, tuple(flat), tuple(reference(r) for r in roots))


def load_nodes(bdd: Any, table: NodeTable) -> list[Node]:
    """Build the roots of ``table`` in ``bdd``, whose variables must be declared in the
    table's level order (as :class:`~playcall.symbolic.context.SymbolicContext` does with
    ``levels=table.bits``) with dynamic reordering off."""
    levels = [bdd.var_at_level(level) for level in range(len(bdd.vars))]
    if tuple(levels) != table.bits:
        raise NodeTableError("the manager's variable order differs from the table's")
    table.check()
    made: list[Any] = [bdd.true]
    nodes = table.nodes
    bits = table.bits
    find_or_add = bdd.find_or_add
    for k in range(0, len(nodes), 3):
        low = nodes[k + 1]
        high = nodes[k + 2]
        low_node = made[low >> 1]
        if low & 1:
            low_node = ~low_node
        made.append(find_or_add(bits[nodes[k]], low_node, made[high >> 1]))
    out: list[Node] = []
    for ref in table.roots:
        node = made[ref >> 1]
        out.append(~node if ref & 1 else node)
    return out
