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

from playcall.symbolic.backend import Node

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
        return u if cube is None else self.ctx.restrict(u, cube)

    def _first(self, moves: Node, targets: list[Node], cube: Node | None) -> Node:
        """Rule 1's composition: per (state, input) the moves into the first target that
        has any; the remaining moves where no target has one."""
        ctx = self.ctx
        chosen = ctx.false
        covered = ctx.false
        domain = self._ex(moves)
        for target in targets:
            step = moves & self._restricted(target, cube) & ~covered
            if step == ctx.false:
                continue
            chosen = chosen | step
            covered = covered | self._ex(step)
            if covered == domain:
                return chosen
        return chosen | (moves & ~covered)

    def choose(
        self,
        moves: Node,
        goal: int,
        cube: Node | None = None,
        current: Mapping[str, int] | None = None,
    ) -> Node:
        """The chosen moves among ``moves`` (M_goal restricted by the minterm ``cube`` of
        current values, possibly with next inputs; ``None`` for no restriction): one next
        output valuation per (state, input) in the domain of ``moves``. ``current``: the
        current values ``cube`` fixes (it makes rule 4 cheaper; same result)."""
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
        ctx = self.ctx
        reached = moves & self._restricted(self.goal_next(goal), cube)
        active = self._ex(reached)
        if active == ctx.false:
            return moves
        moves = reached | (moves & ~active)
        g = goal
        for _ in range(self.n - 1):
            g = (g + 1) % self.n
            if self.controller.goal_has_next[g]:
                break
            both = moves & active & self._restricted(self.goal_next(g), cube)
            has_both = self._ex(both)
            stop = active & ~has_both
            if stop != ctx.false:
                pool = moves & stop
                lowest = self._first(pool, list(self.rings_next(g)), cube)
                moves = (moves & ~stop) | lowest
            moves = (moves & ~has_both) | both
            active = has_both
            if active == ctx.false:
                break
        return moves

    def _keep_then_smallest(
        self, moves: Node, cube: Node | None, current: Mapping[str, int] | None
    ) -> Node:
        ctx = self.ctx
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
