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
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from playcall.controller.model import Controller, ControllerState
from playcall.controller.symbolic import SymbolicController
from playcall.errors import PlaycallError
from playcall.symbolic.backend import Node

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


def _minterms(ctx: Any, u: Node, bits: list[str]) -> np.ndarray:
    """The minterms of ``u`` over ``bits`` (``u``'s support must be among them) as a
    uint8 array, one row per minterm, one column per bit."""
    import numpy as np

    bdd = ctx.bdd
    column = {bit: k for k, bit in enumerate(bits)}
    width = len(bits)
    true_pointer = int(bdd.true) & ~1
    memo: dict[int, np.ndarray] = {}
    empty = np.zeros((0, width), dtype=np.int8)
    full = np.full((1, width), -1, dtype=np.int8)

    def cubes_of(root: Any) -> np.ndarray:
        # iterative post-order over (node, complemented) pairs
        stack: list[tuple[Any, bool]] = [(root, False)]
        while stack:
            node, ready = stack.pop()
            key = int(node)
            if key in memo:
                continue
            if key & ~1 == true_pointer:
                memo[key] = full if key == int(bdd.true) else empty
                continue
            negated = key & 1
            low, high = node.low, node.high
            if negated:
                low, high = ~low, ~high
            if not ready:
                stack.append((node, True))
                for child in (low, high):
                    if int(child) not in memo:
                        stack.append((child, False))
                continue
            col = column[node.var]
            low_rows = memo[int(low)]
            high_rows = memo[int(high)]
            if len(low_rows) and len(high_rows):
                rows = np.concatenate((low_rows, high_rows))
                rows[: len(low_rows), col] = 0
                rows[len(low_rows) :, col] = 1
            elif len(low_rows):
                rows = low_rows.copy()
                rows[:, col] = 0
            elif len(high_rows):
                rows = high_rows.copy()
                rows[:, col] = 1
            else:
                rows = empty
            memo[key] = rows
        return memo[int(root)]

    rows = cubes_of(u)
    for col in range(width):
        free = rows[:, col] < 0
        if not free.any():
            continue
        doubled = rows[free].copy()
        rows = rows.copy() if rows is full else rows
        rows[free, col] = 0
        doubled[:, col] = 1
        rows = np.concatenate((rows, doubled))
    return rows.astype(np.uint8)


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
    return Controller(
        name=controller.name,
        spec=spec,
        states=states,
        initial=initial_ids,
        successors=tuple(successors),
        vehicles=controller.vehicles,
        goals=controller.goal_labels,
        metadata=controller.metadata,
    )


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
        current = list(ctx.current_bits)
        step_bits = current + list(ctx.env_next_bits) + list(ctx.sys_next_bits)
        # states: (values..., goal) rows
        state_rows: list[Any] = []
        for h in range(extractor.n):
            if reached[h] == ctx.false:
                continue
            rows = _minterms(ctx, reached[h], current)
            values = _values(ctx, rows, current, names, next=False)
            state_rows.append(np.column_stack((values, np.full(len(values), h))))
        states = np.concatenate(state_rows) if state_rows else np.zeros((0, len(names) + 1))
        states = np.unique(states, axis=0)
        index = {tuple(int(x) for x in row): k for k, row in enumerate(states)}
        # transitions: (source key, input values, target key)
        edges: list[tuple[int, tuple[int, ...], int]] = []
        in_positions = [names.index(n) for n in inputs]
        for j in range(extractor.n):
            if reached[j] == ctx.false:
                continue
            extractor.note(f"explicit: transitions of goal {j + 1} of {extractor.n}")
            step = reached[j] & extractor.chosen(j)
            pieces: list[tuple[Node, int]] = []
            if controller.goal_has_next[j]:
                goal = controller.goals[j]
                pieces.append((step & goal, (j + 1) % extractor.n))
                pieces.append((step & ~goal, j))
            else:
                pieces.append((step, j))
            for piece, start in pieces:
                if piece == ctx.false:
                    continue
                for h, part in extractor.partition(start):
                    edge_set = piece & ctx.prime(part)
                    if edge_set == ctx.false:
                        continue
                    rows = _minterms(ctx, edge_set, step_bits)
                    source = _values(ctx, rows, step_bits, names, next=False)
                    target = _values(ctx, rows, step_bits, names, next=True)
                    for src, tgt in zip(source.tolist(), target.tolist(), strict=True):
                        edges.append(
                            (
                                index[(*src, j)],
                                tuple(tgt[p] for p in in_positions),
                                index[(*tgt, h)],
                            )
                        )
        # initial states
        first = extractor.initial()
        initial_keys: list[tuple[tuple[int, ...], int]] = []
        for h, part in extractor.partition(0):
            rows = _minterms(ctx, first & part, current)
            for values in _values(ctx, rows, current, names, next=False).tolist():
                if controller.semantics == "robotics":
                    order: tuple[int, ...] = tuple(values)
                else:
                    order = tuple(values[p] for p in in_positions)
                initial_keys.append((order, index[(*values, h)]))
    finally:
        ctx.set_dynamic_reordering(previous)
    initial_keys.sort()
    out_lists: list[list[tuple[tuple[int, ...], int]]] = [[] for _ in range(len(states))]
    for src, key, tgt in edges:
        out_lists[src].append((key, tgt))
    for lst in out_lists:
        lst.sort()
    # breadth-first numbering
    number: dict[int, int] = {}
    order_list: list[int] = []
    queue: deque[int] = deque()

    def visit(k: int) -> int:
        found = number.get(k)
        if found is None:
            found = len(order_list)
            number[k] = found
            order_list.append(k)
            queue.append(k)
        return found

    initial_ids = tuple(visit(k) for _, k in initial_keys)
    successors: list[tuple[int, ...]] = []
    while queue:
        k = queue.popleft()
        successors.append(tuple(visit(t) for _, t in out_lists[k]))
    machine_states = tuple(
        ControllerState(i, tuple(int(x) for x in states[k][:-1]), int(states[k][-1]))
        for i, k in enumerate(order_list)
    )
    return Controller(
        name=controller.name,
        spec=spec,
        states=machine_states,
        initial=initial_ids,
        successors=tuple(successors),
        vehicles=controller.vehicles,
        goals=controller.goal_labels,
        metadata=controller.metadata,
    )
