"""Counter-strategies: how the environment wins an unrealizable GR(1) game.

The environment's winning region is the complement of W and is computed by the dual
fixpoint (Könighofer, "Debugging formal specifications with simplified
counterstrategies", MSc thesis, TU Graz 2009; Könighofer, Hofferek and Bloem, "Debugging
formal specifications using simple counterstrategies", FMCAD 2009; slugs'
``--counterStrategy``). Negating slugs' combined form of the GR(1) fixpoint,

    W = νZ. ⋀_j μY. ⋁_i νX. cpre((J_j ∧ Z') ∨ Y' ∨ (¬J_i^e ∧ X'))

gives, with ``epre(T) = ¬cpre(¬T) = ∃x'. (∀y'. ρe) ∧ ∀y'. (ρs → T)``,

    ¬W = μZ. ⋁_j νY. ⋀_i μX. epre((¬J_j ∨ Z') ∧ Y' ∧ (J_i^e ∨ X'))

(here Z, Y, X are the environment's sets). Reading: the environment enters ring Z^k by
fixing a system goal j that it blocks; inside Y_{k,j} it keeps the play in Y_{k,j}, never
lets J_j hold unless the play drops to a lower ring Z^{k-1}, and visits each of its own
goals J_i^e in turn, steering down the attractor rings X_{k,j,i}^l towards J_i^e. The
environment strategy's memory is (j, i).

Moves of the environment (deterministic; targets in this order, first one possible):
a step where the system has no legal move at all (a deadlock of ρs), a step into the
lowest lower ring Z^{k'} (k' < k), then the step of the fixpoint above. Among the inputs
reaching the target, every input keeps its current value if possible, otherwise takes its
smallest value (spec order). :func:`play_counterstrategy` plays this strategy against a
system (by default: the smallest legal outputs, keeping current values) and returns a
concrete losing run: a deadlock, a lasso that violates a system goal while satisfying all
environment goals, or a failed initial condition.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal, TypeAlias

from playcall.symbolic.backend import Node
from playcall.synthesis.errors import StrategyError
from playcall.synthesis.gr1 import Solution, losing_initial

__all__ = [
    "CounterStrategy",
    "EnvRing",
    "LosingReason",
    "LosingRun",
    "SysChoice",
    "counterstrategy",
    "play_counterstrategy",
]

Valuation = tuple[tuple[str, int], ...]
LosingReason: TypeAlias = Literal[
    "initial", "deadlock", "safety", "liveness", "max_steps", "assumption"
]
SysChoice: TypeAlias = Callable[
    [Mapping[str, int] | None, Mapping[str, int]], Mapping[str, int] | None
]
"""A system player: ``choice(current, inputs)`` returns next outputs for the current
valuation (``None`` at the initial step) and the environment's (next) inputs; returning
``None`` lets the default player choose."""


@dataclass(frozen=True, slots=True, eq=False)
class EnvRing:
    """Iteration k of the environment's least fixpoint: ``region`` = Z^k (cumulative);
    ``blocks[j]`` = Y_{k,j}; ``attractors[j][i]`` = the cumulative rings X^1 ⊆ X^2 ⊆ …
    of environment goal i inside Y_{k,j}."""

    region: Node
    blocks: tuple[Node, ...]
    attractors: tuple[tuple[tuple[Node, ...], ...], ...]


@dataclass(frozen=True, eq=False)
class CounterStrategy:
    """The environment's winning region and rings (``env_winning`` = ¬W)."""

    solution: Solution
    env_winning: Node
    rings: tuple[EnvRing, ...]
    iterations: int

    @property
    def unrealizable(self) -> bool:
        game = self.solution.game
        return losing_initial(game, ~self.env_winning, self.solution.semantics) != (
            game.context.false
        )


@dataclass(frozen=True, slots=True)
class LosingRun:
    """A concrete run won by the environment.

    ``states``: full valuations (spec order). ``blocked_goal[t]``: the system goal the
    environment blocks at step t. ``reason``:

    * ``"initial"``: for ``initial_inputs`` the system has no initial outputs satisfying
      its initial condition (``states`` is empty) or chose outputs violating it;
    * ``"deadlock"``: after the last state, for the next inputs ``final_inputs`` the
      system has no move allowed by its safety;
    * ``"safety"``: the system player chose outputs violating its safety (last state);
    * ``"liveness"``: a lasso, ``states[loop_start:]`` repeats forever, never reaching
      the blocked system goal while every environment goal holds in the loop;
    * ``"assumption"``: the system player escaped by violating an environment assumption;
    * ``"max_steps"``: cut off.
    """

    states: tuple[Valuation, ...]
    blocked_goal: tuple[int, ...]
    reason: LosingReason
    initial_inputs: Valuation
    loop_start: int | None = None
    final_inputs: Valuation | None = None

    def values(self) -> list[dict[str, int]]:
        return [dict(s) for s in self.states]


def counterstrategy(solution: Solution) -> CounterStrategy:
    """Compute the environment's fixpoint for ``solution``'s game (any solution, also one
    computed with ``realizability_only``)."""
    game = solution.game
    ctx = game.context
    trans = solution.transition
    goals = game.sys_goals
    assumptions = game.env_goals
    region = ctx.false
    rings: list[EnvRing] = []
    iterations = 0
    while True:
        region_next = ctx.prime(region)
        grown = region
        blocks: list[Node] = []
        attractors: list[tuple[tuple[Node, ...], ...]] = []
        for goal in goals:
            escape = ~goal | region_next
            block = ctx.true
            while True:
                base = escape & ctx.prime(block)
                new_block = ctx.true
                per_assumption: list[tuple[Node, ...]] = []
                for assumption in assumptions:
                    attractor = ctx.false
                    steps: list[Node] = []
                    while True:
                        iterations += 1
                        new = trans.epre_next(base & (assumption | ctx.prime(attractor)))
                        if new == attractor:
                            break
                        attractor = new
                        steps.append(attractor)
                    per_assumption.append(tuple(steps))
                    new_block = new_block & attractor
                if new_block == block:
                    break
                block = new_block
            blocks.append(block)
            attractors.append(tuple(per_assumption))
            grown = grown | block
        if grown == region:
            break
        region = grown
        rings.append(EnvRing(region, tuple(blocks), tuple(attractors)))
    return CounterStrategy(solution, region, tuple(rings), iterations)


class _Player:
    def __init__(self, cs: CounterStrategy) -> None:
        self.cs = cs
        sol = cs.solution
        self.game = sol.game
        self.ctx = sol.game.context
        self.trans = sol.transition
        spec = sol.spec
        self.names = tuple(v.name for v in spec.variables)
        self.inputs = tuple(v.name for v in spec.variables if v.owner == "env")
        self.outputs = tuple(v.name for v in spec.variables if v.owner == "sys")
        self.goals = self.game.sys_goals
        self.assumptions = self.game.env_goals
        self.assumption_has_next = tuple(c.has_next for c in self.game.env_liveness)
        self.rings_next = [self.ctx.prime(r.region) for r in cs.rings]

    def valuation(self, values: Mapping[str, int]) -> Valuation:
        return tuple((n, int(values[n])) for n in self.names)

    def ring(self, cube: Node) -> int:
        for k, ring in enumerate(self.cs.rings):
            if self.ctx.holds(ring.region, cube):
                return k
        raise StrategyError("the state is not won by the environment")

    def sys_moves(self, cube: Node) -> Node:
        """ρs restricted to the state (over next bits)."""
        return self.ctx.conj(self.ctx.restrict(c.node, cube) for c in self.trans.clusters)

    def env_move(
        self, cube: Node, current: dict[str, int], j: int, i: int
    ) -> tuple[dict[str, int], int, int]:
        """The environment's next inputs and its memory (j, i) for the move."""
        ctx = self.ctx
        k = self.ring(cube)
        ring = self.cs.rings[k]
        if not ctx.holds(ring.blocks[j], cube):
            j = next(jj for jj, b in enumerate(ring.blocks) if ctx.holds(b, cube))
        m = len(self.assumptions)
        full_cycle = True
        for _ in range(m):
            if self.assumption_has_next[i] or not ctx.holds(self.assumptions[i], cube):
                full_cycle = False
                break
            i = (i + 1) % m
        ysys = self.trans.sys_next_bits
        env_ok = ctx.restrict(self.trans.env_transition, cube)
        if ysys:
            env_ok = ctx.forall(ysys, env_ok)
        moves = self.sys_moves(cube)
        lower = self.rings_next[k - 1] if k > 0 else ctx.false
        escape = ctx.restrict(~self.goals[j], cube) | lower
        block_next = ctx.prime(ring.blocks[j])
        if full_cycle:
            stay = escape & block_next
        else:
            steps = ring.attractors[j][i]
            level = next(
                (lv for lv, x in enumerate(steps) if ctx.holds(x, cube)), len(steps) - 1
            )
            below = ctx.prime(steps[level - 1]) if level > 0 else ctx.false
            stay = escape & block_next & (ctx.restrict(self.assumptions[i], cube) | below)
        targets = [ctx.false, *self.rings_next[:k], stay]
        for target in targets:
            forced = ctx.or_forall(~moves, target, ysys) if ysys else (~moves | target)
            options = env_ok & forced
            if options != ctx.false:
                x = ctx.pick(options, self.inputs, next=True, keep=current)
                if x is not None:
                    return x, j, i
        raise StrategyError("internal error: no environment move")  # pragma: no cover


def play_counterstrategy(
    cs: CounterStrategy,
    sys_choice: SysChoice | None = None,
    *,
    max_steps: int = 1000,
) -> LosingRun:
    """Play the environment's counter-strategy against ``sys_choice`` (default: the
    smallest legal outputs, keeping current values) from a losing initial condition.

    Raises ``ValueError`` if the specification is realizable."""
    player = _Player(cs)
    ctx = player.ctx
    game = player.game
    semantics = cs.solution.semantics
    losing = losing_initial(game, ~cs.env_winning, semantics)
    if losing == ctx.false:
        raise ValueError("the specification is realizable: the environment has no win")
    theta = game.env_init_node & game.sys_init_node
    if semantics == "robotics":
        start = ctx.pick(losing, player.names)
        assert start is not None
        x0 = {n: start[n] for n in player.inputs}
        y0: dict[str, int] | None = {n: start[n] for n in player.outputs}
    else:
        picked = ctx.pick(losing, player.inputs)
        assert picked is not None
        x0 = picked
        x_cube = ctx.minterm(x0)
        allowed = ctx.restrict(theta, x_cube)
        chosen = sys_choice(None, dict(x0)) if sys_choice is not None else None
        if chosen is None:
            y0 = ctx.pick(allowed, player.outputs)
        else:
            y0 = {n: int(chosen[n]) for n in player.outputs}
            if not ctx.holds(allowed, ctx.minterm(y0)):
                y0 = None
    initial_inputs = tuple((n, x0[n]) for n in player.inputs)
    if y0 is None:
        return LosingRun((), (), "initial", initial_inputs)
    current = x0 | y0
    states: list[Valuation] = []
    blocked: list[int] = []
    seen: dict[tuple[Valuation, int, int], int] = {}
    j, i = 0, 0
    cube = ctx.minterm(current)
    if not ctx.holds(cs.env_winning, cube):
        return LosingRun(
            (player.valuation(current),), (0,), "assumption", initial_inputs
        )
    for _ in range(max_steps):
        valuation = player.valuation(current)
        x, j, i = player.env_move(cube, current, j, i)
        key = (valuation, j, i)
        if key in seen:
            return LosingRun(
                tuple(states), tuple(blocked), "liveness", initial_inputs, seen[key]
            )
        seen[key] = len(states)
        states.append(valuation)
        blocked.append(j)
        x_cube = ctx.minterm(x, next=True)
        allowed = ctx.restrict(player.sys_moves(cube), x_cube)
        if allowed == ctx.false:
            return LosingRun(
                tuple(states),
                tuple(blocked),
                "deadlock",
                initial_inputs,
                final_inputs=tuple((n, x[n]) for n in player.inputs),
            )
        chosen = sys_choice(dict(current), dict(x)) if sys_choice is not None else None
        keep = {n: current[n] for n in player.outputs}
        if chosen is None:
            y = ctx.pick(allowed, player.outputs, next=True, keep=keep)
            assert y is not None
        else:
            y = {n: int(chosen[n]) for n in player.outputs}
            if not ctx.holds(allowed, ctx.minterm(y, next=True)):
                states.append(player.valuation(x | y))
                blocked.append(j)
                return LosingRun(tuple(states), tuple(blocked), "safety", initial_inputs)
        step_cube = cube & ctx.minterm(x | y, next=True)
        m = len(player.assumptions)
        if player.assumption_has_next[i] and ctx.holds(player.assumptions[i], step_cube):
            i = (i + 1) % m
        current = x | y
        cube = ctx.minterm(current)
        if not ctx.holds(cs.env_winning, cube):
            states.append(player.valuation(current))
            blocked.append(j)
            return LosingRun(tuple(states), tuple(blocked), "assumption", initial_inputs)
    return LosingRun(tuple(states), tuple(blocked), "max_steps", initial_inputs)
