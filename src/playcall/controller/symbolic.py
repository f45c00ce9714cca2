"""The symbolic controller: the strategy as BDDs, the main product of synthesis.

A :class:`SymbolicController` holds, in one ``dd.cudd`` manager with the bits of the
spec's variables (:class:`~playcall.symbolic.context.SymbolicContext`):

* ``moves[j]``: the moves M_j(s, x', y') allowed while the controller pursues system goal
  j (:mod:`playcall.synthesis.relation`): for every state s of the winning region and every
  admissible next input x', at least one next output y';
* ``goals[j]``: the goal J_j, which drives the goal counter (rule below);
* ``rings[j]``: goal j's rings Y^1 ⊆ … ⊆ W, used only to *prefer* moves
  (:mod:`playcall.controller.choice`);
* ``winning`` W, ``initial`` (the initial states), ``env_safety`` ρe.

A state of the controller is a valuation of every variable and the goal counter j. The
counter starts at 0 and, in every state, first passes every goal over current values the
state satisfies (at most once around); after a step that satisfies a step goal (a goal
over next values) the counter passes it too. Steps are Mealy: for the next inputs x' the
controller takes the move of M_j that :class:`~playcall.controller.choice.MoveChooser`
prefers. Nothing here needs the GR(1) solver: a controller file (format version 2,
docs/controller-format.md) is loaded into a fresh manager and runs as it is.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, TypeAlias

from playcall.errors import plural
from playcall.spec.model import GR1Spec
from playcall.symbolic.backend import Node, load_cudd
from playcall.symbolic.context import SymbolicContext

if TYPE_CHECKING:
    from playcall.controller.choice import MoveChooser
    from playcall.controller.model import Controller

__all__ = ["AnyController", "ControllerError", "SymbolicController", "describe"]


class ControllerError(ValueError):
    """A valuation outside a variable's domain or with missing values."""


@dataclass(frozen=True, eq=False)
class SymbolicController:
    name: str
    spec: GR1Spec
    context: SymbolicContext
    semantics: str
    moves: tuple[Node, ...]
    goals: tuple[Node, ...]
    goal_has_next: tuple[bool, ...]
    rings: tuple[tuple[Node, ...], ...]
    winning: Node
    initial: Node
    env_safety: Node
    vehicles: tuple[str, ...] = ()
    goal_labels: tuple[str, ...] = ()
    metadata: tuple[tuple[str, str], ...] = field(default=())
    explicit: Controller | None = None  # the explicit machine, when it was enumerated

    # --- sizes ---------------------------------------------------------------------------

    @property
    def goal_count(self) -> int:
        return len(self.goals)

    @cached_property
    def node_count(self) -> int:
        """Nodes of all the controller's BDDs together (shared nodes counted once)."""
        count: int = load_cudd().count_nodes(list(self.roots()))
        return count

    @property
    def move_nodes(self) -> int:
        count: int = load_cudd().count_nodes(list(self.moves))
        return count

    def roots(self) -> tuple[Node, ...]:
        """Every BDD of the controller, in the file's order."""
        return (
            self.winning,
            self.initial,
            self.env_safety,
            *self.moves,
            *self.goals,
            *(ring for rings in self.rings for ring in rings),
        )

    def state_count(self) -> int:
        """The number of valuations in the winning region (not the explicit machine's
        reachable states; see :func:`playcall.controller.extract.reachable_count`)."""
        names = [v.name for v in self.spec.variables]
        return self.context.count(self.winning, names)

    # --- stepping ------------------------------------------------------------------------

    @cached_property
    def chooser(self) -> MoveChooser:
        from playcall.controller.choice import MoveChooser

        return MoveChooser(self)

    @cached_property
    def _names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.spec.variables)

    @cached_property
    def _inputs(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.spec.inputs)

    @cached_property
    def _outputs(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.spec.outputs)

    def _cube(self, values: Mapping[str, int], names: tuple[str, ...], *, next: bool) -> Node:
        selected: dict[str, int] = {}
        for name in names:
            if name not in values:
                raise ControllerError(f"missing value of {name!r}")
            selected[name] = int(values[name])
        try:
            return self.context.minterm(selected, next=next)
        except ValueError as error:
            raise ControllerError(str(error)) from None

    def advance(self, state: Node, goal: int) -> int:
        """The counter after passing the goals over current values that hold in ``state``
        (a minterm of current values), from ``goal``, at most once around."""
        ctx = self.context
        n = len(self.goals)
        for _ in range(n):
            if self.goal_has_next[goal] or not ctx.holds(self.goals[goal], state):
                break
            goal = (goal + 1) % n
        return goal

    def in_domain(self, values: Mapping[str, int]) -> bool:
        """Whether the valuation is in the winning region (the controller can run from it
        with any goal counter)."""
        cube = self._cube(values, self._names, next=False)
        return self.context.holds(self.winning, cube)

    def initial_state(
        self, inputs: Mapping[str, int], outputs: Mapping[str, int] | None = None
    ) -> tuple[dict[str, int], int] | None:
        """The initial state for the initial ``inputs``: the given ``outputs`` if that is an
        initial state, else (``outputs=None``) the smallest initial outputs; ``None`` when
        there is none (the inputs break the environment's initial condition)."""
        ctx = self.context
        x_cube = self._cube(inputs, self._inputs, next=False)
        if outputs is not None:
            cube = x_cube & self._cube(outputs, self._outputs, next=False)
            if not ctx.holds(self.initial, cube):
                return None
            values = {n: int(inputs[n]) for n in self._inputs}
            values.update({n: int(outputs[n]) for n in self._outputs})
        else:
            chosen = ctx.pick(ctx.restrict(self.initial, x_cube), self._outputs)
            if chosen is None:
                return None
            values = {n: int(inputs[n]) for n in self._inputs}
            values.update(chosen)
        cube = self._cube(values, self._names, next=False)
        return {n: values[n] for n in self._names}, self.advance(cube, 0)

    @cached_property
    def _steps(self) -> dict[tuple[tuple[int, ...], int, tuple[int, ...]], Any]:
        return {}

    STEP_CACHE = 65_536
    """Steps remembered (state, goal, inputs → next state): a vehicle revisits its states,
    and a remembered step is a dictionary lookup instead of BDD operations."""

    def successor(
        self, values: Mapping[str, int], goal: int, inputs: Mapping[str, int]
    ) -> tuple[dict[str, int], int] | None:
        """The next state from (``values``, ``goal``) for the next ``inputs``; ``None``
        when no move is allowed (the inputs break the environment's safety assumptions, or
        the state is outside the winning region)."""
        try:
            key = (
                tuple(int(values[n]) for n in self._names),
                goal,
                tuple(int(inputs[n]) for n in self._inputs),
            )
        except KeyError as error:
            raise ControllerError(f"missing value of {error.args[0]!r}") from None
        cache = self._steps
        found = cache.get(key, False)
        if found is not False:
            return None if found is None else (dict(found[0]), found[1])
        result = self._successor(values, goal, inputs)
        if len(cache) >= self.STEP_CACHE:
            cache.clear()
        cache[key] = None if result is None else (dict(result[0]), result[1])
        return result

    def _successor(
        self, values: Mapping[str, int], goal: int, inputs: Mapping[str, int]
    ) -> tuple[dict[str, int], int] | None:
        ctx = self.context
        if not 0 <= goal < len(self.goals):
            raise ControllerError(f"goal counter {goal} is outside 0..{len(self.goals) - 1}")
        state = self._cube(values, self._names, next=False)
        step = state & self._cube(inputs, self._inputs, next=True)
        moves = ctx.restrict(self.moves[goal], step)
        if moves == ctx.false:
            return None
        bits = None
        if len(ctx.current_bits) + len(ctx.env_next_bits) > 64:  # restrict by support only
            bits = ctx.assignment(values) | ctx.assignment(inputs, next=True)
        chosen = self.chooser.choose(moves, goal, step, values, bits)
        picked = ctx.pick(chosen, self._outputs, next=True)
        assert picked is not None, "a chosen move has no output valuation"
        nxt = {n: int(inputs[n]) for n in self._inputs}
        nxt.update(picked)
        nxt = {n: nxt[n] for n in self._names}
        after = goal
        if self.goal_has_next[goal]:
            full = state & self._cube(nxt, self._names, next=True)
            if ctx.holds(self.goals[goal], full):
                after = (goal + 1) % len(self.goals)
        return nxt, self.advance(self._cube(nxt, self._names, next=False), after)


AnyController: TypeAlias = "Controller | SymbolicController"
"""What a controller file holds: the explicit machine (format version 1) or the symbolic
controller (version 2)."""


def describe(controller: AnyController) -> str:
    """A short size description: ``"540 states"`` for an explicit machine, ``"symbolic:
    1,234 BDD nodes, 4 goals"`` for a symbolic controller without one."""
    if isinstance(controller, SymbolicController):
        if controller.explicit is not None:
            return plural(len(controller.explicit.states), "state", grouped=True)
        return (
            f"symbolic: {plural(controller.node_count, 'BDD node', grouped=True)}, "
            f"{plural(controller.goal_count, 'goal')}"
        )
    return plural(len(controller.states), "state", grouped=True)
