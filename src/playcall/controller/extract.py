"""The explicit machine of a symbolic controller, enumerated in bulk.

The explicit controller (:class:`~playcall.controller.model.Controller`) lists the
reachable states (valuation, goal counter) of a symbolic controller and, per state, one
successor per admissible next input valuation. It is computed with BDD operations over
all states and inputs at once, never one BDD call per transition:

1. **Choose.** For every goal j, the moves the controller takes,
   C_j = :meth:`MoveChooser.choose` (M_j): a deterministic relation over (s, x', y').
2. **Counter partition.** For a starting counter value g, the sets A_{g→h}(s) of states
   in which the counter, passing satisfied goals from g, stops at h (a prefix of the goals
   after g holds, goal h does not, or every goal holds and h = g).
3. **Reach.** The reachable states per counter value, R_h, are the least fixpoint of
   R_h ⊇ Init ∧ A_{0→h} and R_h ⊇ A_{g→h} ∧ unprime(∃s. R_j ∧ C_j) (g = j, or j+1 after
   a satisfied step goal). Their number is known before anything is enumerated, so
   ``max_states`` is checked first.
4. **Enumerate.** The minterms of R_j ∧ C_j ∧ A'_{g→h} are read off the BDDs as arrays
   (one Python step per BDD node, the don't-care bits expanded with numpy), giving the
   transitions with their successors' counters.
5. **Number.** States are numbered breadth-first from the initial states (one per
   admissible initial input valuation under ``"slugs"`` semantics, with the smallest
   outputs; every initial state under ``"robotics"``), successors in lexicographic order
   of the next inputs — the order of the machine the engine enumerated state by state
   before (:func:`playcall.synthesis.explicit_machine`), so both give the same machine.

Why one module of this size: the two extraction methods (all states at once, state by
state) and their vectorized helpers must build the same machine, and the tests compare
them.
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from playcall.controller.model import Controller, ControllerState
from playcall.controller.symbolic import SymbolicController
from playcall.errors import PlaycallError
from playcall.symbolic.backend import Node
from playcall.symbolic.nodetable import NodeTable, dump_nodes

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "DEFAULT_MAX_STATES",
    "StateLimitExceeded",
    "explicit_controller",
    "reachable_bound",
    "reachable_count",
]

DEFAULT_MAX_STATES = 200_000
TRANSITIONS_PER_STATE = 50
"""The transition limit is ``TRANSITIONS_PER_STATE * max_states`` (ten million by
default): a few states with millions of admissible inputs each are as far out of reach
as millions of states."""

Progress = Callable[[str], None]


class StateLimitExceeded(PlaycallError):
    """The explicit machine would have more than ``max_states`` states (or more than
    ``TRANSITIONS_PER_STATE * max_states`` transitions)."""

    def __init__(
        self, states: int | None, max_states: int, *, transitions: int | None = None
    ) -> None:
        if transitions is not None:
            what = (
                f"{transitions:,} transitions, more than the limit of "
                f"{TRANSITIONS_PER_STATE * max_states:,}"
            )
        else:
            count = f"{states:,} states" if states is not None else "more states"
            what = f"{count}, more than the limit of {max_states:,}"
        super().__init__(
            f"the explicit controller would have {what}; the symbolic controller runs "
            "without it (leave out --explicit, or raise --max-states)"
        )
        self.states = states
        self.max_states = max_states
        self.transitions = transitions


class _Extractor:
    def __init__(self, controller: SymbolicController, progress: Progress | None) -> None:
        self.controller = controller
        self.ctx = controller.context
        self.progress = progress
        self.n = len(controller.goals)
        self._partition: dict[int, tuple[tuple[int, Node], ...]] = {}
        self._chosen: dict[int, Node] = {}

    def note(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text)

    def chosen(self, j: int) -> Node:
        node = self._chosen.get(j)
        if node is None:
            sc = self.controller
            node = sc.chooser.choose(sc.moves[j], j)
            self._chosen[j] = node
        return node

    def partition(self, start: int) -> tuple[tuple[int, Node], ...]:
        """(h, A_{start→h}) over current bits, for the h that can occur."""
        cached = self._partition.get(start)
        if cached is not None:
            return cached
        ctx = self.ctx
        sc = self.controller
        parts: dict[int, Node] = {}
        prefix = ctx.true
        for k in range(self.n):
            g = (start + k) % self.n
            if sc.goal_has_next[g]:
                parts[g] = parts.get(g, ctx.false) | prefix
                prefix = ctx.false
                break
            stop = prefix & ~sc.goals[g]
            if stop != ctx.false:
                parts[g] = parts.get(g, ctx.false) | stop
            prefix = prefix & sc.goals[g]
            if prefix == ctx.false:
                break
        if prefix != ctx.false:
            parts[start] = parts.get(start, ctx.false) | prefix
        result = tuple(sorted(parts.items()))
        self._partition[start] = result
        return result

    def initial(self) -> Node:
        sc = self.controller
        if sc.semantics == "robotics":
            return sc.initial
        return sc.chooser.smallest_outputs(sc.initial)

    def images(self, j: int, states: Node) -> list[tuple[int, Node]]:
        """(start counter, next states as current bits) of the steps from ``states`` with
        counter j."""
        ctx = self.ctx
        sc = self.controller
        step = states & self.chosen(j)
        if step == ctx.false:
            return []
        cube = ctx.cube(ctx.current_bits)
        if sc.goal_has_next[j]:
            goal = sc.goals[j]
            passed = ctx.unprime(ctx.exist_cube(cube, step & goal))
            stayed = ctx.unprime(ctx.exist_cube(cube, step & ~goal))
            return [((j + 1) % self.n, passed), (j, stayed)]
        return [(j, ctx.unprime(ctx.exist_cube(cube, step)))]

    def reach(self) -> list[Node]:
        ctx = self.ctx
        reached = [ctx.false] * self.n
        frontier = [ctx.false] * self.n
        for h, part in self.partition(0):
            frontier[h] = frontier[h] | (self.initial() & part)
        rounds = 0
        while any(f != ctx.false for f in frontier):
            rounds += 1
            for h in range(self.n):
                reached[h] = reached[h] | frontier[h]
            if rounds % 8 == 0:
                self.note(f"explicit: reachable states, round {rounds}")
            new = [ctx.false] * self.n
            for j in range(self.n):
                if frontier[j] == ctx.false:
                    continue
                for start, image in self.images(j, frontier[j]):
                    if image == ctx.false:
                        continue
                    for h, part in self.partition(start):
                        new[h] = new[h] | (image & part)
            frontier = [new[h] & ~reached[h] for h in range(self.n)]
        return reached

    def count(self, reached: list[Node]) -> int:
        names = [v.name for v in self.controller.spec.variables]
        return sum(self.ctx.count(r, names) for r in reached if r != self.ctx.false)


def reachable_bound(controller: SymbolicController) -> int:
    """A cheap upper bound of the explicit machine's states: the valuations reachable
    with *any* allowed move (the counter ignored) times the number of goals."""
    ctx = controller.context
    previous = ctx.set_dynamic_reordering(False)
    try:
        moves = ctx.disj(controller.moves)
        reached = controller.initial
        while True:
            grown = reached | ctx.unprime(ctx.and_exists(reached, moves, ctx.current_bits))
            if grown == reached:
                break
            reached = grown
    finally:
        ctx.set_dynamic_reordering(previous)
    names = [v.name for v in controller.spec.variables]
    return ctx.count(reached, names) * len(controller.goals)


def reachable_count(controller: SymbolicController) -> int:
    """The number of states of the explicit machine (computed symbolically)."""
    extractor = _Extractor(controller, None)
    return extractor.count(extractor.reach())


# --- minterms as arrays -------------------------------------------------------------------


def _minterms(ctx: Any, u: Node, bits: list[str]) -> Any:
    """The minterms of ``u`` over ``bits`` (``u``'s support must be among them) as a
    uint8 array, one row per minterm, one column per bit.

    All rows go down the BDD's node table together, one level per round (numpy, no Python
    step per node or per row): a row at a node of this level splits into its low and high
    child, a row whose node is below this level doubles (the bit is free), and rows that
    reach *false* are dropped."""

    table = dump_nodes(ctx.bdd, [u])
    return _table_minterms(table, _node_array(table), table.roots[0], bits)


def _node_array(table: NodeTable) -> Any:
    import numpy as np

    return np.array(table.nodes, dtype=np.int64).reshape(-1, 3)


def _table_minterms(table: NodeTable, nodes: np.ndarray, root: int, bits: list[str]) -> Any:
    """:func:`_minterms` of the reference ``root`` of ``table`` (``nodes``: its node array)."""
    import numpy as np

    column = {bit: k for k, bit in enumerate(bits)}
    width = len(bits)
    if root >> 1 == 0:  # a constant
        base = np.zeros((1 if root == 0 else 0, width), dtype=np.uint8)
        return _expand_free(base, list(range(width)))
    node_level = np.concatenate(([len(table.bits)], nodes[:, 0]))  # node 0: the terminal
    if width <= 62:
        return _packed_minterms(table, nodes, node_level, root, column, width)
    rows = np.zeros((1, width), dtype=np.uint8)
    refs = np.array([root], dtype=np.int64)
    for level, bit in enumerate(table.bits):
        keep = refs != 1
        rows, refs = rows[keep], refs[keep]
        if len(refs) == 0:
            break
        col = column.get(bit)
        here = node_level[refs >> 1] == level
        if col is None:
            if here.any():
                raise ValueError(f"the function depends on {bit!r}, which is not listed")
            continue
        k = (refs[here] >> 1) - 1
        flip = refs[here] & 1
        at, free = rows[here], rows[~here]
        low_rows = at.copy()
        low_rows[:, col] = 0
        high_rows = at.copy()
        high_rows[:, col] = 1
        free_high = free.copy()
        free_high[:, col] = 1
        free_refs = refs[~here]
        rows = np.concatenate((low_rows, high_rows, free, free_high))
        refs = np.concatenate((nodes[k, 1] ^ flip, nodes[k, 2] ^ flip, free_refs, free_refs))
    return rows[refs == 0]


def _packed_minterms(
    table: NodeTable,
    nodes: np.ndarray,
    node_level: np.ndarray,
    root: int,
    column: dict[str, int],
    width: int,
) -> Any:
    """:func:`_table_minterms` for at most 62 bits: each row is a bit mask in one int64.
    The walk follows the BDD's paths (a skipped level marks its bit as free instead of
    doubling the rows); the free bits are expanded once at the end, bit by bit, only on
    the rows where that bit is free."""
    import numpy as np

    rows = np.zeros(1, dtype=np.int64)
    free = np.zeros(1, dtype=np.int64)  # per row, the bits that its path skipped
    refs = np.array([root], dtype=np.int64)
    for level, bit in enumerate(table.bits):
        keep = refs != 1
        if not keep.all():
            rows, free, refs = rows[keep], free[keep], refs[keep]
        if len(refs) == 0:
            break
        col = column.get(bit)
        here = node_level[refs >> 1] == level
        if col is None:
            if here.any():
                raise ValueError(f"the function depends on {bit!r}, which is not listed")
            continue
        mask = np.int64(1 << col)
        if here.all():
            k = (refs >> 1) - 1
            flip = refs & 1
            rows = np.concatenate((rows, rows | mask))
            free = np.concatenate((free, free))
            refs = np.concatenate((nodes[k, 1] ^ flip, nodes[k, 2] ^ flip))
            continue
        at = refs[here]
        k = (at >> 1) - 1
        flip = at & 1
        at_rows, at_free = rows[here], free[here]
        away = ~here
        rows = np.concatenate((at_rows, at_rows | mask, rows[away]))
        free = np.concatenate((at_free, at_free, free[away] | mask))
        refs = np.concatenate((nodes[k, 1] ^ flip, nodes[k, 2] ^ flip, refs[away]))
    done = refs == 0
    rows, free = rows[done], free[done]
    for col in range(width):
        mask = np.int64(1 << col)
        chosen = (free & mask) != 0
        if chosen.any():
            rows = np.concatenate((rows, rows[chosen] | mask))
            free = np.concatenate((free, free[chosen]))
    if sys.byteorder != "little":  # pragma: no cover - every supported machine is
        rows = rows.byteswap()
    bits = np.unpackbits(rows.view(np.uint8).reshape(-1, 8), axis=1, bitorder="little")
    return np.asfortranarray(bits[:, :width])  # the readers take whole columns


def _expand_free(rows: np.ndarray, columns: list[int]) -> np.ndarray:
    import numpy as np

    for col in columns:
        high = rows.copy()
        high[:, col] = 1
        low = rows.copy()
        low[:, col] = 0
        rows = np.concatenate((low, high))
    return rows


def _table_columns(
    table: NodeTable, column: dict[str, int], fallback: dict[str, int] | None = None
) -> Any:
    """Per level of ``table``, the column of its bit in the rows (-1: not in the rows)."""
    import numpy as np

    out = []
    for bit in table.bits:
        found = column.get(bit)
        if found is None and fallback is not None:
            found = fallback.get(bit)
        out.append(-1 if found is None else found)
    return np.array(out, dtype=np.int64)


def _evaluate(nodes: np.ndarray, depth: int, root: int, rows: np.ndarray, columns: Any) -> Any:
    """The value of the function ``root`` of a node table (``nodes``: its node array,
    ``depth``: its number of bits) on every row (a boolean array): all rows walk down the
    table together, one level per round."""
    import numpy as np

    refs = np.full(len(rows), root, dtype=np.int64)
    index = np.arange(len(rows))
    for _ in range(depth + 1):
        node = refs >> 1
        active = node > 0
        if not active.any():
            break
        k = node[active] - 1
        col = columns[nodes[k, 0]]
        if (col < 0).any():
            raise ValueError("a goal mentions a bit that the rows do not have")
        bit = rows[index[active], col].astype(bool)
        child = np.where(bit, nodes[k, 2], nodes[k, 1])
        refs[active] = child ^ (refs[active] & 1)
    return (refs & 1) == 0


def _advance(start: Any, holds: list[Any], n: int) -> Any:
    """Rule 1 on every row: from ``start``, pass the goals that hold (``holds[g]``, a
    boolean array; ``None`` for a step goal, where the counter stops), at most once
    around."""
    import numpy as np

    result = start.copy()
    moving = np.ones(len(start), dtype=bool)
    for k in range(n):
        goal = (start + k) % n
        stop = np.zeros(len(start), dtype=bool)
        for g in range(n):
            here = moving & (goal == g)
            if not here.any():
                continue
            held = holds[g]
            stop[here] = True if held is None else ~held[here]
        result[moving & stop] = goal[moving & stop]
        moving &= ~stop
        if not moving.any():
            return result
    result[moving] = start[moving]  # every goal holds: back where it started
    return result


def _values(ctx: Any, rows: np.ndarray, bits: list[str], names: list[str], *, next: bool) -> Any:
    """Decode bit rows to variable values (one column per name)."""
    import numpy as np

    column = {bit: k for k, bit in enumerate(bits)}
    out = np.zeros((len(rows), len(names)), dtype=np.int64)
    for k, name in enumerate(names):
        enc = ctx.encoding(name)
        value = np.zeros(len(rows), dtype=np.int64)
        for bit in enc.next_bits if next else enc.bits:
            value = (value << 1) | rows[:, column[bit]].astype(np.int64)
        out[:, k] = value + enc.low
    return out


GLOBAL_FACTOR = 8
"""The global method (all states at once) is used when :func:`reachable_bound` is at
most this many times ``max_states``; otherwise states are enumerated one by one, which
stops as soon as the limit is passed."""


def explicit_controller(
    controller: SymbolicController,
    *,
    max_states: int = DEFAULT_MAX_STATES,
    progress: Progress | None = None,
) -> Controller:
    """The explicit machine of ``controller``; raises :class:`StateLimitExceeded` past
    ``max_states`` reachable states (before enumerating any, when the machine is small
    enough for the global method; otherwise once the limit is passed)."""
    if reachable_bound(controller) > GLOBAL_FACTOR * max_states:
        return _state_by_state(controller, max_states, progress)
    return _all_at_once(controller, max_states, progress)


def _state_by_state(
    controller: SymbolicController, max_states: int, progress: Progress | None
) -> Controller:
    """Breadth-first, one BDD restriction per state (all its inputs at once)."""
    ctx = controller.context
    spec = controller.spec
    extractor = _Extractor(controller, progress)
    names = [v.name for v in spec.variables]
    inputs = [v.name for v in spec.inputs]
    in_positions = [names.index(n) for n in inputs]
    current = list(ctx.current_bits)
    next_bits = list(ctx.env_next_bits) + list(ctx.sys_next_bits)
    ids: dict[tuple[tuple[int, ...], int], int] = {}
    order: list[tuple[tuple[int, ...], int]] = []
    queue: deque[tuple[tuple[int, ...], int]] = deque()

    def visit(key: tuple[tuple[int, ...], int]) -> int:
        found = ids.get(key)
        if found is None:
            if len(order) >= max_states:
                raise StateLimitExceeded(None, max_states)
            found = len(order)
            ids[key] = found
            order.append(key)
            queue.append(key)
            if found % 1000 == 999:
                extractor.note(f"explicit: {found + 1:,} states")
        return found

    previous = ctx.set_dynamic_reordering(False)
    try:
        first = extractor.initial()
        initial_keys: list[tuple[tuple[int, ...], tuple[tuple[int, ...], int]]] = []
        for h, part in extractor.partition(0):
            rows = _minterms(ctx, first & part, current)
            for values in _values(ctx, rows, current, names, next=False).tolist():
                sort = tuple(values) if controller.semantics == "robotics" else tuple(
                    values[p] for p in in_positions
                )
                initial_keys.append((sort, (tuple(values), h)))
        initial_keys.sort()
        initial_ids = tuple(visit(key) for _, key in initial_keys)
        successors: list[tuple[int, ...]] = []
        transitions = 0
        limit = TRANSITIONS_PER_STATE * max_states
        while queue:
            values, j = queue.popleft()
            valuation = dict(zip(names, values, strict=True))
            cube = ctx.minterm(valuation)
            moves = ctx.restrict(controller.moves[j], cube)
            chosen = controller.chooser.choose(moves, j, cube, valuation)
            pieces: list[tuple[Node, int]] = []
            if controller.goal_has_next[j]:
                goal = ctx.restrict(controller.goals[j], cube)
                pieces = [(chosen & goal, (j + 1) % extractor.n), (chosen & ~goal, j)]
            else:
                pieces = [(chosen, j)]
            transitions += ctx.count(chosen, names, next=True)
            if transitions > limit:
                raise StateLimitExceeded(None, max_states, transitions=transitions)
            edges: list[tuple[tuple[int, ...], tuple[tuple[int, ...], int]]] = []
            for piece, start in pieces:
                if piece == ctx.false:
                    continue
                for h, part in extractor.partition(start):
                    edge_set = piece & ctx.prime(part)
                    if edge_set == ctx.false:
                        continue
                    rows = _minterms(ctx, edge_set, next_bits)
                    for target in _values(ctx, rows, next_bits, names, next=True).tolist():
                        edges.append((tuple(target[p] for p in in_positions), (tuple(target), h)))
            edges.sort()
            successors.append(tuple(visit(key) for _, key in edges))
    finally:
        ctx.set_dynamic_reordering(previous)
    states = tuple(ControllerState(i, key[0], key[1]) for i, key in enumerate(order))
    return _machine(controller, states, initial_ids, successors)


def _all_at_once(
    controller: SymbolicController, max_states: int, progress: Progress | None
) -> Controller:
    """All states at once (the module docstring's steps)."""
    import numpy as np

    ctx = controller.context
    spec = controller.spec
    extractor = _Extractor(controller, progress)
    previous = ctx.set_dynamic_reordering(False)
    try:
        for j in range(extractor.n):
            extractor.note(f"explicit: choosing moves for goal {j + 1} of {extractor.n}")
            extractor.chosen(j)
        reached = extractor.reach()
        total = extractor.count(reached)
        if total > max_states:
            raise StateLimitExceeded(total, max_states)
        width = len(ctx.current_bits) + len(ctx.next_bits)
        transitions = sum(
            round(ctx.bdd.count(reached[j] & extractor.chosen(j), nvars=width))
            for j in range(extractor.n)
            if reached[j] != ctx.false
        )
        if transitions > TRANSITIONS_PER_STATE * max_states:
            raise StateLimitExceeded(total, max_states, transitions=transitions)
        names = [v.name for v in spec.variables]
        inputs = [v.name for v in spec.inputs]
        in_positions = [names.index(n) for n in inputs]
        current = list(ctx.current_bits)
        step_bits = current + list(ctx.env_next_bits) + list(ctx.sys_next_bits)
        radix = [v.domain_size for v in spec.variables] + [extractor.n]
        lows = np.array([v.low for v in spec.variables], dtype=np.int64)
        space = 1
        for r in radix:
            space *= r
        if space >= 1 << 62:  # pragma: no cover - beyond any explicit machine
            raise StateLimitExceeded(None, max_states)

        def keys(values: Any, goal: Any) -> Any:
            """Mixed-radix keys of (values, goal) rows (the goal least significant)."""
            out = np.zeros(len(values), dtype=np.int64)
            for k in range(len(names)):
                out = out * radix[k] + (values[:, k] - lows[k])
            return out * extractor.n + goal

        in_radix = [radix[p] for p in in_positions]

        def input_keys(values: Any) -> Any:
            out = np.zeros(len(values), dtype=np.int64)
            for r, p in zip(in_radix, in_positions, strict=True):
                out = out * r + (values[:, p] - lows[p])
            return out

        first = extractor.initial()
        live = [j for j in range(extractor.n) if reached[j] != ctx.false]
        steps = [reached[j] & extractor.chosen(j) for j in live]
        starts = [first & part for _, part in extractor.partition(0)]
        table = dump_nodes(
            ctx.bdd, [*(reached[j] for j in live), *steps, *starts, *controller.goals]
        )
        node_array = _node_array(table)
        state_refs = table.roots[: len(live)]
        step_refs = table.roots[len(live) : 2 * len(live)]
        start_refs = table.roots[2 * len(live) : 2 * len(live) + len(starts)]
        goal_refs = table.roots[2 * len(live) + len(starts) :]
        state_keys: list[Any] = []
        for h, ref in zip(live, state_refs, strict=True):
            rows = _table_minterms(table, node_array, ref, current)
            state_keys.append(keys(_values(ctx, rows, current, names, next=False), h))
        all_keys = np.unique(np.concatenate(state_keys)) if state_keys else np.zeros(0, np.int64)
        # transitions: source index, input key, target index
        sources: list[Any] = []
        labels: list[Any] = []
        targets: list[Any] = []
        column = {bit: k for k, bit in enumerate(step_bits)}
        goal_columns = _table_columns(table, column)
        # the goals on the next states, with their current bits read from the next ones
        next_columns = _table_columns(
            table, {bit: column[bit + "'"] for bit in ctx.current_bits}, column
        )
        for j, ref in zip(live, step_refs, strict=True):
            extractor.note(f"explicit: transitions of goal {j + 1} of {extractor.n}")
            rows = _table_minterms(table, node_array, ref, step_bits)
            source = _values(ctx, rows, step_bits, names, next=False)
            target = _values(ctx, rows, step_bits, names, next=True)
            start = np.full(len(rows), j, dtype=np.int64)
            if controller.goal_has_next[j]:
                passed = _evaluate(node_array, len(table.bits), goal_refs[j], rows, goal_columns)
                start[passed] = (j + 1) % extractor.n
            holds = [
                None
                if controller.goal_has_next[g]
                else _evaluate(node_array, len(table.bits), goal_refs[g], rows, next_columns)
                for g in range(extractor.n)
            ]
            counter = _advance(start, holds, extractor.n)
            sources.append(np.searchsorted(all_keys, keys(source, j)))
            labels.append(input_keys(target))
            targets.append(np.searchsorted(all_keys, keys(target, counter)))
        # initial states, in the order of their inputs (all values under "robotics")
        initial_rows: list[Any] = []
        initial_index: list[Any] = []
        for (h, _), ref in zip(extractor.partition(0), start_refs, strict=True):
            rows = _table_minterms(table, node_array, ref, current)
            values = _values(ctx, rows, current, names, next=False)
            robotics = controller.semantics == "robotics"
            initial_rows.append(values if robotics else values[:, in_positions])
            initial_index.append(np.searchsorted(all_keys, keys(values, h)))
    finally:
        ctx.set_dynamic_reordering(previous)
    count = len(all_keys)
    src = np.concatenate(sources) if sources else np.zeros(0, np.int64)
    lab = np.concatenate(labels) if labels else np.zeros(0, np.int64)
    tgt = np.concatenate(targets) if targets else np.zeros(0, np.int64)
    order = np.lexsort((lab, src))
    tgt = tgt[order]
    lengths = np.bincount(src, minlength=count)
    offsets = np.concatenate(([0], np.cumsum(lengths)))
    if initial_rows:
        init_values = np.concatenate(initial_rows)
        init_index = np.concatenate(initial_index)
        columns_first_last = tuple(init_values[:, k] for k in range(init_values.shape[1]))
        init_order = np.lexsort(tuple(reversed(columns_first_last)))
        init_index = init_index[init_order]
    else:
        init_index = np.zeros(0, np.int64)
    # breadth-first numbering, one layer at a time
    new_id = np.full(count, -1, dtype=np.int64)
    visited: list[Any] = []

    def first_unseen(candidates: Any) -> Any:
        """The candidates not numbered yet, each once, in order of first appearance;
        numbered next."""
        unseen = candidates[new_id[candidates] < 0]
        if len(unseen) == 0:
            return unseen
        unique, where = np.unique(unseen, return_index=True)
        fresh = unique[np.argsort(where, kind="stable")]
        numbered = sum(len(v) for v in visited)
        new_id[fresh] = np.arange(numbered, numbered + len(fresh))
        visited.append(fresh)
        return fresh

    frontier = first_unseen(init_index)
    initial_ids = tuple(int(k) for k in new_id[init_index])
    while len(frontier):
        sizes = lengths[frontier]
        total_out = int(sizes.sum())
        if total_out == 0:
            break
        base = np.repeat(offsets[frontier] - np.concatenate(([0], np.cumsum(sizes)[:-1])), sizes)
        gathered = tgt[np.arange(total_out) + base]
        frontier = first_unseen(gathered)
    order_old = np.concatenate(visited) if visited else np.zeros(0, np.int64)
    sizes = lengths[order_old]
    total_out = int(sizes.sum())
    base = np.repeat(offsets[order_old] - np.concatenate(([0], np.cumsum(sizes)[:-1])), sizes)
    flat = new_id[tgt[np.arange(total_out) + base]].tolist()
    bounds = np.concatenate(([0], np.cumsum(sizes))).tolist()
    successors = tuple(
        tuple(flat[bounds[k] : bounds[k + 1]]) for k in range(len(order_old))
    )
    # decode the states' keys back to values
    decoded = all_keys[order_old]
    goals_col = decoded % extractor.n
    rest = decoded // extractor.n
    columns: list[Any] = []
    for k in reversed(range(len(names))):
        columns.append(rest % radix[k] + lows[k])
        rest = rest // radix[k]
    values_rows = (
        np.column_stack(list(reversed(columns))).tolist() if columns else [[] for _ in decoded]
    )
    machine_states = tuple(
        ControllerState(i, tuple(row), int(g))
        for i, (row, g) in enumerate(zip(values_rows, goals_col.tolist(), strict=True))
    )
    return _machine(controller, machine_states, initial_ids, successors)


def _machine(
    controller: SymbolicController,
    states: tuple[ControllerState, ...],
    initial: tuple[int, ...],
    successors: Sequence[tuple[int, ...]],
) -> Controller:
    """The explicit machine of ``controller`` with these states and transitions."""
    return Controller(
        name=controller.name,
        spec=controller.spec,
        states=states,
        initial=initial,
        successors=tuple(successors),
        vehicles=controller.vehicles,
        goals=controller.goal_labels,
        metadata=controller.metadata,
    )
