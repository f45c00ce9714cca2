"""Which of the allowed moves the controller takes: the documented preferences.

A symbolic controller allows, for goal j, the moves M_j (see
:mod:`playcall.synthesis.relation`); every one of them is correct. The executor, the
explicit extraction and the code generator take one of them by these rules, applied in
order, each keeping a non-empty subset of the moves for every (state, input):

1. **Lowest ring.** For a step goal, the moves that take the goal step first; then the
   moves into the lowest ring Y^1', Y^2', … of goal j that some move reaches: the
   shortest way to the goal.
2. **Environment-consistent outputs** (only when ρe mentions next outputs): the moves
   that keep ρe true, when there are any.
3. **Look-ahead.** When some moves reach J_j, only those; then, for the goals j+1, j+2, …
   in counter order (up to the first step goal), the moves that reach that goal too while
   there are any, and for the first goal no kept move reaches, the moves into its lowest
   ring. So when the inputs make the current goal trivially true, the vehicle already
   heads for the next one.
4. **Keep, then smallest.** Outputs in the spec's order: an output keeps its current value
   when some kept move allows it; otherwise it takes its smallest allowed value (bit by
   bit, most significant first).

Each rule is a *priority composition* on BDDs: ``first(A, B) = A ∨ (B ∧ ¬∃y'. A)`` keeps
A's moves where A has any and B's elsewhere. :class:`MoveChooser` applies the rules to a
move relation over any restriction: all states and inputs at once (a deterministic
relation for explicit extraction and code generation), one state (its successors for
every input), or one state and input (one step of the executor). The result is the same
move either way: the rules are the step rules of
:class:`playcall.synthesis.strategy.SymbolicStrategy`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from playcall.symbolic.backend import Node, union

if TYPE_CHECKING:
    from playcall.controller.symbolic import SymbolicController

__all__ = ["MoveChooser"]


class MoveChooser:
    """Applies the preference rules to moves of a :class:`SymbolicController`."""

    def __init__(self, controller: SymbolicController) -> None:
        self.controller = controller
        ctx = self.ctx = controller.context
        self.n = len(controller.goals)
        self.y_cube = ctx.cube(ctx.sys_next_bits)
        ybits = set(ctx.sys_next_bits)
        self.env_mentions_outputs = bool(ctx.support(controller.env_safety) & ybits)
        self._goal_next: dict[int, Node] = {}
        self._rings_next: dict[int, tuple[Node, ...]] = {}
        self._winning_next: Node | None = None
        self._same: dict[str, Node] = {}
        self._bits: Mapping[str, bool] | None = None
        self._supports: dict[Node, tuple[str, ...]] = {}

    # --- cached helpers ----------------------------------------------------------------

    def goal_next(self, g: int) -> Node:
        node = self._goal_next.get(g)
        if node is None:
            node = self.ctx.prime(self.controller.goals[g])
            self._goal_next[g] = node
        return node

    def rings_next(self, g: int) -> tuple[Node, ...]:
        nodes = self._rings_next.get(g)
        if nodes is None:
            nodes = tuple(self.ctx.prime(y) for y in self.controller.rings[g])
            self._rings_next[g] = nodes
        return nodes

    def winning_next(self) -> Node:
        if self._winning_next is None:
            self._winning_next = self.ctx.prime(self.controller.winning)
        return self._winning_next

    def same(self, name: str) -> Node:
        """next value of output ``name`` = its current value"""
        node = self._same.get(name)
        if node is None:
            ctx = self.ctx
            enc = ctx.encoding(name)
            node = ctx.true
            for bit, nbit in zip(enc.bits, enc.next_bits, strict=True):
                node = node & ctx.var(nbit).equiv(ctx.var(bit))
            self._same[name] = node
        return node

    # --- the rules ------------------------------------------------------------------

    def _ex(self, u: Node) -> Node:
        return self.ctx.exist_cube(self.y_cube, u)

    def _restricted(self, u: Node, cube: Node | None) -> Node:
        if cube is None:
            return u
        bits = self._bits
        if bits is None:
            return self.ctx.restrict(u, cube)
        # one step: the cofactor by the bits of u's support only (Cudd_bddRestrict by
        # the whole cube costs time in the cube's size: 0.2 ms on a 155-bit cube)
        support = self._supports.get(u)
        if support is None:
            support = tuple(sorted(self.ctx.support(u)))
            self._supports[u] = support
        values = {b: bits[b] for b in support if b in bits}
        if not values:
            return u
        result: Node = self.ctx.bdd.let(values, u)
        return result

    def _first(self, moves: Node, targets: list[Node], cube: Node | None) -> Node:
        """Rule 1's composition: per (state, input) the moves into the first target that
        has any; the remaining moves where no target has one."""
        ctx = self.ctx
        remaining = moves  # the moves of the states no target covered yet
        chosen: list[Node] = []
        for target in targets:
            step = remaining & self._restricted(target, cube)
            if step == ctx.false:
                continue
            chosen.append(step)
            remaining = remaining & ~self._ex(step)
            if remaining == ctx.false:
                break
        chosen.append(remaining)
        result: Node = union(ctx.false, chosen)
        return result

    def choose(
        self,
        moves: Node,
        goal: int,
        cube: Node | None = None,
        current: Mapping[str, int] | None = None,
        bits: Mapping[str, bool] | None = None,
    ) -> Node:
        """The chosen moves among ``moves`` (M_goal restricted by the minterm ``cube`` of
        current values, possibly with next inputs; ``None`` for no restriction): one next
        output valuation per (state, input) in the domain of ``moves``. ``current``: the
        current values ``cube`` fixes (it makes rule 4 cheaper; same result); ``bits``:
        the bit values ``cube`` fixes (it makes restricting cheaper; same result)."""
        self._bits = bits if cube is not None else None
        try:
            return self._choose(moves, goal, cube, current)
        finally:
            self._bits = None

    def _choose(
        self, moves: Node, goal: int, cube: Node | None, current: Mapping[str, int] | None
    ) -> Node:
        ctx = self.ctx
        controller = self.controller
        if moves == ctx.false:
            return moves
        step_goal = controller.goal_has_next[goal]
        targets: list[Node] = []
        if step_goal:
            targets.append(controller.goals[goal] & self.winning_next())
        targets.extend(self.rings_next(goal))
        moves = self._first(moves, targets, cube)
        if self.env_mentions_outputs:
            preferred = moves & self._restricted(controller.env_safety, cube)
            has = self._ex(preferred)
            moves = preferred | (moves & ~has)
        if not step_goal:
            moves = self._look_ahead(moves, goal, cube)
        return self._keep_then_smallest(moves, cube, current)

    def _look_ahead(self, moves: Node, goal: int, cube: Node | None) -> Node:
        # ``live``: the moves of the states still looking ahead (``active``); the moves
        # of the other states are final (``pieces``)
        ctx = self.ctx
        live = moves & self._restricted(self.goal_next(goal), cube)
        if live == ctx.false:
            return moves
        active = self._ex(live)
        pieces = [moves & ~active]
        g = goal
        for _ in range(self.n - 1):
            g = (g + 1) % self.n
            if self.controller.goal_has_next[g]:
                break
            both = live & self._restricted(self.goal_next(g), cube)
            if both == live:
                continue
            reached = self._ex(both)
            stop = active & ~reached
            if stop != ctx.false:
                pieces.append(self._first(live & stop, list(self.rings_next(g)), cube))
            live = both
            active = reached
            if active == ctx.false:
                break
        pieces.append(live)
        result: Node = union(ctx.false, pieces)
        return result

    def _keep_then_smallest(
        self, moves: Node, cube: Node | None, current: Mapping[str, int] | None
    ) -> Node:
        ctx = self.ctx
        if cube is None:
            return self._keep_then_smallest_all(moves)
        for var in self.controller.spec.outputs:
            enc = ctx.encoding(var.name)
            if current is not None:
                same = ctx.value_cube(var.name, int(current[var.name]), next=True)
            else:
                same = self._restricted(self.same(var.name), cube)
            kept = moves & same
            has = self._ex(kept)
            if has != ctx.false:
                moves = kept | (moves & ~has)
            for bit in enc.next_bits:
                low = moves & ~ctx.var(bit)
                has = self._ex(low)
                moves = low | (moves & ~has)
        return moves

    def _keep_then_smallest_all(self, moves: Node) -> Node:
        """Rule 4 for all states at once, bit by bit as cofactors: the chosen value of bit
        b is f_b = ¬∃y'. moves|b=0, and the moves go on as moves|b=f_b (without b); the
        result is the domain ∧ ∧_b (b ↔ f_b). The same relation as the step-by-step
        composition above, with fewer and smaller operations."""
        ctx = self.ctx
        bdd = ctx.bdd
        chosen: list[tuple[str, Node]] = []
        for var in self.controller.spec.outputs:
            same = self.same(var.name)
            has = self._ex(moves & same)
            if has != ctx.false:
                moves = moves & (same | ~has)
            for bit in ctx.encoding(var.name).next_bits:
                low: Node = bdd.let({bit: False}, moves)
                high: Node = bdd.let({bit: True}, moves)
                value = ~self._ex(low)
                chosen.append((bit, value))
                moves = ctx.ite(value, high, low)
        levels: dict[str, int] = bdd.var_levels
        for bit, value in sorted(chosen, key=lambda item: levels[item[0]], reverse=True):
            moves = moves & ctx.var(bit).equiv(value)
        return moves

    def smallest_outputs(self, states: Node) -> Node:
        """One state per input valuation: the smallest outputs (current bits), variable by
        variable in the spec's order (the initial choice under ``"slugs"`` semantics)."""
        ctx = self.ctx
        cube = ctx.cube(ctx.sys_bits)
        for var in self.controller.spec.outputs:
            for bit in ctx.encoding(var.name).bits:
                low = states & ~ctx.var(bit)
                has = ctx.exist_cube(cube, low)
                states = low | (states & ~has)
        return states
